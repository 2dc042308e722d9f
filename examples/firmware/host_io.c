/* host_io.c: fw_io.h on a desktop (the host build of the same demo, for comparison). */
#include <stdio.h>
#include <stdlib.h>

#include "fw_io.h"

void fw_write(const char *text) {
    fputs(text, stdout);
}

void fw_exit(int status) {
    fflush(stdout);
    exit(status);
}
