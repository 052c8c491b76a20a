#include "check.h"

int g_check_failures = 0;

void test_print_u32(uint32_t v) {
  char buf[11];
  int n = 10;
  buf[n] = '\0';
  do {
    buf[--n] = (char)('0' + (int)(v % 10u));
    v /= 10u;
  } while (v != 0u && n > 0);
  test_print(&buf[n]);
}

void test_print_hex(const uint8_t* bytes, uint32_t n) {
  static const char kDigits[] = "0123456789abcdef";
  char buf[3];
  buf[2] = '\0';
  for (uint32_t k = 0; k < n; ++k) {
    buf[0] = kDigits[bytes[k] >> 4];
    buf[1] = kDigits[bytes[k] & 0xFu];
    test_print(buf);
  }
}

void check_failed(const char* file, int line, const char* what) {
  ++g_check_failures;
  test_print("  CHECK failed: ");
  test_print(file);
  test_print(":");
  test_print_u32((uint32_t)line);
  test_print(": ");
  test_print(what);
  test_print("\n");
}
