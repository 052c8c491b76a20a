// Minimal reproducer of the TSan runtime losing a signal (see README.md here): the shape of
// PlantProcess.SigtermStopsThePlantCleanly..., without the project. A child process installs a
// SIGTERM handler (SA_RESTART | SA_RESETHAND, as rt::InstallStopSignalHandlers), tells the parent
// it is ready and makes its thread's first blocking call, ppoll in 50 ms steps until the handler
// has set a flag. The parent sends SIGTERM as soon as it reads "ready", 30 times.
//
//   g++ -std=c++20 -O1 -fsanitize=thread tools/sanitizers/tsan_lost_signal_repro.cpp \
//       -o /tmp/repro && /tmp/repro
//
// Without -fsanitize=thread: "0 of 30 SIGTERMs lost". With it (g++ 12.2 and clang++ 14 alike),
// now and then a few: the child polls on with the flag unset until SIGKILL (measured 5 of 120
// with g++, 2 of 90 with clang++). The SIGTERM arrives while the runtime mmaps the thread's
// signal context at that first blocking call; the handler, finding none yet, maps a second one
// and marks the signal pending in it; the interrupted code then stores its own over it, and the
// pending signal is gone (SA_RESETHAND has reset SIGTERM, so a second one would kill).
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

namespace {

std::atomic<bool> g_stop{false};
void OnStop(int /*signal*/) { g_stop.store(true); }

int Child(int fd) {
  struct sigaction action {};
  action.sa_handler = OnStop;
  sigemptyset(&action.sa_mask);
  action.sa_flags = static_cast<int>(SA_RESTART | SA_RESETHAND);
  sigaction(SIGTERM, &action, nullptr);
  send(fd, "ready", 5, MSG_DONTWAIT);
  while (!g_stop.load()) {
    pollfd p{fd, POLLIN, 0};
    const timespec step{0, 50'000'000};
    ppoll(&p, 1, &step, nullptr);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2) return Child(std::atoi(argv[1]));
  int lost = 0;
  for (int run = 0; run < 30; ++run) {
    int sv[2];
    socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv);
    std::string fd = std::to_string(sv[1]);
    char* args[] = {argv[0], fd.data(), nullptr};
    pid_t pid = 0;
    if (posix_spawn(&pid, "/proc/self/exe", nullptr, nullptr, args, environ) != 0) return 2;
    char ready[8];
    recv(sv[0], ready, sizeof ready, 0);
    kill(pid, SIGTERM);
    bool stopped = false;
    for (int i = 0; i < 200 && !stopped; ++i) {  // 2 s
      stopped = waitpid(pid, nullptr, WNOHANG) == pid;
      if (!stopped) usleep(10'000);
    }
    if (!stopped) {
      ++lost;
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
    close(sv[0]);
    close(sv[1]);
  }
  std::printf("%d of 30 SIGTERMs lost\n", lost);
  return lost == 0 ? 0 : 1;
}
