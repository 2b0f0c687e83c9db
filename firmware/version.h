/** @file version.h @brief The project's version, as host_sim reports it too (host_sim/__init__.py). */
#ifndef RBFCTL_VERSION_H
#define RBFCTL_VERSION_H

#define RBFCTL_VERSION "0.2.0"

#endif /* RBFCTL_VERSION_H */
