/* fw_io.h: the only services the demo needs from its platform.
 * Target: ARM semihosting (semihost.c); host: stdio (host_io.c). */
#ifndef FW_IO_H
#define FW_IO_H

void fw_write(const char *text);   /* write a NUL-terminated string to the console */
void fw_exit(int status);          /* end the program; 0 = success */

#endif /* FW_IO_H */
