#ifndef BLDC_INV_TEST_CHECK_H
#define BLDC_INV_TEST_CHECK_H
/* A test harness small enough for a bare-metal image: the same tests run on the host and on
 * the emulated Cortex-M4F, printing through test_print (stdout there, semihosting here). */

#include <stdint.h>

/* Provided by the program that links the tests. */
void test_print(const char* s);

void test_print_u32(uint32_t v);
void test_print_hex(const uint8_t* bytes, uint32_t n);
void check_failed(const char* file, int line, const char* what);
extern int g_check_failures;

#define CHECK(cond)                                      \
  do {                                                   \
    if (!(cond)) check_failed(__FILE__, __LINE__, #cond); \
  } while (0)

typedef struct {
  const char* name;
  void (*run)(void);
} test_case;

/* The guard's tests (guard_test.c). */
extern const test_case kGuardTests[];
extern const uint32_t kGuardTestCount;

/* Runs every test (the inverter's, then the guard's); prints one line per failed test and
 * "N passed, N failed". Returns the number of failed tests. */
int run_inverter_tests(void);
/* Prints the frame vectors ("V <id> <len> <bytes>" lines) the host and MCU builds must agree
 * on bit for bit. */
void print_frame_vectors(void);

#endif
