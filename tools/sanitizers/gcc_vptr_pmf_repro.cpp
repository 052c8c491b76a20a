// Minimal reproducer of the g++ 12 wrong code behind the asan build's LCM failures (see
// README.md here). No LCM: this is the shape of LCMMHSubscription::cb_func in LCM's
// lcm-cpp-impl.hpp, a call through a pointer to member function whose object and member
// pointer are both members of a polymorphic object.
//
//   g++ -std=c++17 -O1 -fsanitize=vptr -fno-sanitize-recover=undefined \
//       tools/sanitizers/gcc_vptr_pmf_repro.cpp -o /tmp/repro && /tmp/repro
//
// g++ 12.2 (Debian 12): SIGSEGV with -fsanitize=vptr alone; with the asan preset's
// -fsanitize=address,undefined a bogus access in Dispatch (here ASan's stack-buffer-underflow;
// in LCM's callback UBSan's "member access within null pointer of type 'LCMMHSubscription'").
// clang++ 14 with the same flags, and g++ without -fsanitize=vptr: "handled 1", exit 0.
// The cause is visible in g++ -S: the non-virtual branch of the member-pointer call re-reads
// the member pointer, for its vptr check, from address 0 instead of from `s` ("movq 0, %rcx",
// "movq 16, %rbp").
#include <cstdio>

namespace {

struct Base {
  virtual ~Base() = default;
};

struct Handler {
  int n = 0;
  void On(int k) { n += k; }
};

struct Subscription : Base {
  Handler* handler = nullptr;
  void (Handler::*method)(int) = nullptr;
};

__attribute__((noinline)) void Dispatch(void* user_data) {
  auto* s = static_cast<Subscription*>(user_data);
  (s->handler->*s->method)(1);  // g++ 12 -fsanitize=vptr: loads through a null pointer here
}

}  // namespace

int main() {
  Handler h;
  auto* s = new Subscription;  // on the heap, as LCM's subscribe() makes it
  s->handler = &h;
  s->method = &Handler::On;
  Dispatch(s);
  delete s;
  std::printf("handled %d\n", h.n);
  return h.n == 1 ? 0 : 1;
}
