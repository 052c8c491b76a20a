/* Bare-metal start of the test image: vector table, .data/.bss, the FPU on, main, and the
 * exit through semihosting (qemu -semihosting: exit status 0 for ApplicationExit, else 1). */

#include <stdint.h>

#include "semihosting.h"

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
int main(void);
void reset_handler(void);
void fault_handler(void);

void fault_handler(void) {
  semihosting_write0("FAULT: the CPU took an exception\n");
  semihosting_exit(false);
}

__attribute__((section(".isr_vector"), used)) static void (*const kVectors[16])(void) = {
    (void (*)(void))(uintptr_t)&_estack, reset_handler, fault_handler, fault_handler,
    fault_handler, fault_handler, fault_handler, 0, 0, 0, 0, fault_handler, fault_handler, 0,
    fault_handler, fault_handler,
};

void reset_handler(void) {
  uint32_t* src = &_sidata;
  for (uint32_t* dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (uint32_t* dst = &_sbss; dst < &_ebss;) *dst++ = 0u;
  volatile uint32_t* const cpacr = (volatile uint32_t*)0xE000ED88u;
  *cpacr |= 0xFu << 20; /* CP10, CP11: full access to the FPU */
  __asm volatile("dsb\n isb" ::: "memory");
  semihosting_exit(main() == 0);
}
