/** @file canshim.h @brief The stand-in CAN bus's hub address (abstract AF_UNIX name). */
#ifndef CANSHIM_H
#define CANSHIM_H

#define CANSHIM_HUB "\0rbfctl-canshim-hub"
#define CANSHIM_MAX_MEMBERS 16

#endif /* CANSHIM_H */
