/*
 * startup.c: vector table, reset handler and semihosting exit for the PIL
 * images on QEMU's mps2-an386 (Cortex-M4F). Hand-written, not generated;
 * needs no C library, so the controller-only image links nothing else.
 *
 * The reset handler enables the FPU (CPACR CP10/CP11 full access) before
 * any float instruction can run (else the core faults with no output),
 * zeroes .bss and calls main; main's return value becomes QEMU's exit
 * status through semihosting SYS_EXIT_EXTENDED. Any fault exits with 70.
 */
#include <stdint.h>

#include "pil_startup.h"

extern uint32_t __bss_start__, __bss_end__, __stack_top;
int main(void);
void Reset_Handler(void);
void Fault_Handler(void);

#define CPACR (*(volatile uint32_t *)0xE000ED88u)

/* ARM semihosting call: operation in r0, parameter in r1, result in r0. */
static uint32_t semihost(uint32_t op, const void *arg) {
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void pil_exit(int code) {
    /* SYS_EXIT_EXTENDED (0x20): {ADP_Stopped_ApplicationExit, code}. */
    uint32_t block[2];
    block[0] = 0x20026u;
    block[1] = (uint32_t)code;
    semihost(0x20u, block);
    for (;;) {
    }
}

void Reset_Handler(void) {
    volatile uint32_t *p; /* volatile: a loop, not a call to the C library's memset */
    CPACR |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    for (p = &__bss_start__; p < &__bss_end__; ++p) *p = 0u;
    pil_exit(main());
}

void Fault_Handler(void) { pil_exit(70); }

/* Initial SP, reset, NMI, HardFault, MemManage, BusFault, UsageFault. */
__attribute__((section(".isr_vector"), used)) static const uintptr_t vectors[7] = {
    (uintptr_t)&__stack_top,   (uintptr_t)Reset_Handler, (uintptr_t)Fault_Handler, (uintptr_t)Fault_Handler,
    (uintptr_t)Fault_Handler, (uintptr_t)Fault_Handler, (uintptr_t)Fault_Handler,
};
