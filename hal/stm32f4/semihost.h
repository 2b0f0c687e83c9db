/** @file semihost.h @brief ARM semihosting (debugger/qemu console) for PIL runs only. */
#ifndef SEMIHOST_H
#define SEMIHOST_H

/** Write a NUL-terminated string to the host console. */
void semihost_write(const char *s);

/** End the program with an exit status the host sees (qemu -semihosting). */
void semihost_exit(int status) __attribute__((noreturn));

#endif /* SEMIHOST_H */
