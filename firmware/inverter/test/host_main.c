/* The inverter library's tests on the host: "--vectors" prints the frame vectors instead. */

#include <stdio.h>
#include <string.h>

#include "check.h"

void test_print(const char* s) { fputs(s, stdout); }

int main(int argc, char** argv) {
  if (argc > 1 && strcmp(argv[1], "--vectors") == 0) {
    print_frame_vectors();
    return 0;
  }
  return run_inverter_tests() == 0 ? 0 : 1;
}
