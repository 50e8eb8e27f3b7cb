/* Minimal Cortex-M4F start-up: vector table, FPU on, .data copied, .bss zeroed, main(). */
#include <stdint.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _stack_top;
int main(void);
void semihost_exit(int success);

void reset_handler(void) {
    /* CP10 and CP11 full access: the hard-float code (ours and the staticlib's) needs it. */
    *(volatile uint32_t *)0xE000ED88 |= 0xFu << 20;
    __asm__ volatile("dsb\n isb" ::: "memory");
    for (uint32_t *s = &_sidata, *d = &_sdata; d < &_edata;) *d++ = *s++;
    for (uint32_t *d = &_sbss; d < &_ebss;) *d++ = 0;
    semihost_exit(main() == 0);
    for (;;) {}
}

static void fault(void) { semihost_exit(0); for (;;) {} }

__attribute__((section(".vector_table"), used))
static const void *vectors[16] = {
    &_stack_top, (const void *)reset_handler, (const void *)fault, (const void *)fault,
    (const void *)fault, (const void *)fault, (const void *)fault, 0, 0, 0, 0,
    (const void *)fault, (const void *)fault, 0, (const void *)fault, (const void *)fault,
};
