/* Startup code of the C test image: the vector table, and a reset handler
 * that copies .data, zeroes .bss, paints the unused stack (for the
 * high-water mark), enables the FPU and calls main. No libc start files. */
#include <stdint.h>

extern uint32_t _sidata[], _sdata[], _edata[], _sbss[], _ebss[], _stack_top[];
extern int main(void);
void svrl_test_exit(int ok);

/* The word the stack is painted with. */
#define STACK_PAINT 0xCCCCCCCCu

void Reset_Handler(void);
static void Fault_Handler(void);

__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(uintptr_t)_stack_top, /* initial SP */
    Reset_Handler,                         /* reset */
    Fault_Handler,                         /* NMI */
    Fault_Handler,                         /* HardFault */
    Fault_Handler,                         /* MemManage */
    Fault_Handler,                         /* BusFault */
    Fault_Handler,                         /* UsageFault */
    0, 0, 0, 0,                            /* reserved */
    Fault_Handler,                         /* SVCall */
    Fault_Handler,                         /* DebugMon */
    0,                                     /* reserved */
    Fault_Handler,                         /* PendSV */
    Fault_Handler,                         /* SysTick */
};

/* A fault (e.g. the library's trap on an impossible panic) ends the run
 * with failure instead of hanging QEMU. */
static void Fault_Handler(void) { svrl_test_exit(0); }

void Reset_Handler(void) {
    uint32_t *src = _sidata, *dst = _sdata;
    while (dst < _edata) *dst++ = *src++;
    for (dst = _sbss; dst < _ebss; dst++) *dst = 0;
    /* Paint from the end of .bss up to 256 bytes below this frame. */
    uint32_t sp;
    __asm volatile("mov %0, sp" : "=r"(sp));
    for (dst = _ebss; (uintptr_t)dst < sp - 256; dst++) *dst = STACK_PAINT;
    /* CPACR: full access to CP10 and CP11 (the FPU); QEMU enforces it. */
    volatile uint32_t *cpacr = (volatile uint32_t *)0xE000ED88u;
    *cpacr |= 0xFu << 20;
    __asm volatile("dsb\n\tisb" ::: "memory");
    svrl_test_exit(main() == 0);
}

/* Deepest stack use: the distance from the top of RAM to the lowest word
 * that is no longer paint. */
uint32_t svrl_test_stack_high_water(void) {
    uint32_t *p = _ebss;
    while (p < _stack_top && *p == STACK_PAINT) p++;
    return (uint32_t)((uintptr_t)_stack_top - (uintptr_t)p);
}
