/* pil_startup.h: what startup.c offers the PIL images (see there). */
#ifndef PIL_STARTUP_H
#define PIL_STARTUP_H

/* Stop QEMU with exit status `code` (semihosting). */
void pil_exit(int code);

#endif /* PIL_STARTUP_H */
