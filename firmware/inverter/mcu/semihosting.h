#ifndef BLDC_INV_MCU_SEMIHOSTING_H
#define BLDC_INV_MCU_SEMIHOSTING_H
/* ARM semihosting (bkpt 0xAB on an M profile): the test image's only I/O. */

#include <stdbool.h>
#include <stdint.h>

static inline uint32_t semihosting_call(uint32_t op, const void* arg) {
  register uint32_t r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}
static inline void semihosting_write0(const char* s) { (void)semihosting_call(0x04u, s); }
__attribute__((noreturn)) static inline void semihosting_exit(bool ok) {
  /* SYS_EXIT with ADP_Stopped_ApplicationExit, or ADP_Stopped_RunTimeErrorUnknown. */
  (void)semihosting_call(0x18u, (const void*)(uintptr_t)(ok ? 0x20026u : 0x20023u));
  for (;;) {
  }
}

#endif
