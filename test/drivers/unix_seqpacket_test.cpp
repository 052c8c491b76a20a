// The AF_UNIX SOCK_SEQPACKET wrapper: message boundaries, deadlines, EOF and reset reported as
// kClosed (never SIGPIPE), truncation, a full queue, and the listener's socket-file hygiene.

#include "bldc/transport/unix_seqpacket.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "bldc/rt/clock.hpp"

namespace bldc::transport {
namespace {

using rt::kNsPerMs;
using rt::MonotonicNowNs;

std::string TempSocketPath(const char* tag) {
  return "/tmp/bldc-seqpacket-test-" + std::to_string(::getpid()) + "-" + tag + ".sock";
}

bool PathExists(const std::string& p) {
  struct stat st {};
  return ::lstat(p.c_str(), &st) == 0;
}

std::array<std::byte, 4> Msg(std::uint8_t a) {
  return {std::byte{a}, std::byte{1}, std::byte{2}, std::byte{3}};
}

TEST(UnixSeqpacket, MessagesArriveWholeAndInOrder) {
  auto [a, b] = SeqpacketSocket::Pair();
  for (std::uint8_t k = 0; k < 5; ++k) ASSERT_EQ(a.TrySend(Msg(k)), SocketStatus::kOk);
  std::array<std::byte, 64> buf{};
  for (std::uint8_t k = 0; k < 5; ++k) {
    std::size_t n = 0;
    ASSERT_EQ(b.Receive(buf, n, MonotonicNowNs() + 100 * kNsPerMs), SocketStatus::kOk);
    EXPECT_EQ(n, 4u);
    EXPECT_EQ(std::to_integer<int>(buf[0]), k);
  }
  std::size_t n = 0;
  EXPECT_EQ(b.TryReceive(buf, n), SocketStatus::kWouldBlock);
}

TEST(UnixSeqpacket, AReceiveWithNothingQueuedTimesOutAtItsDeadline) {
  auto [a, b] = SeqpacketSocket::Pair();
  std::array<std::byte, 16> buf{};
  std::size_t n = 0;
  const std::int64_t start = MonotonicNowNs();
  EXPECT_EQ(b.Receive(buf, n, start + 5 * kNsPerMs), SocketStatus::kTimeout);
  const std::int64_t waited = MonotonicNowNs() - start;
  EXPECT_GE(waited, 5 * kNsPerMs);
  EXPECT_LT(waited, 100 * kNsPerMs);
  EXPECT_EQ(b.WaitReadable(MonotonicNowNs() + 1 * kNsPerMs), SocketStatus::kTimeout);
}

TEST(UnixSeqpacket, AMessageLongerThanTheBufferIsReportedTruncatedWithItsRealLength) {
  auto [a, b] = SeqpacketSocket::Pair();
  std::array<std::byte, 32> big{};
  ASSERT_EQ(a.TrySend(big), SocketStatus::kOk);
  std::array<std::byte, 8> small{};
  std::size_t n = 0;
  EXPECT_EQ(b.TryReceive(small, n), SocketStatus::kTruncated);
  EXPECT_EQ(n, 32u);
  EXPECT_EQ(b.TryReceive(small, n), SocketStatus::kWouldBlock) << "the rest is discarded";
}

TEST(UnixSeqpacket, APeerThatClosedIsReportedAsClosedOnReceiveAndSendWithoutSigpipe) {
  auto [a, b] = SeqpacketSocket::Pair();
  ASSERT_EQ(a.TrySend(Msg(9)), SocketStatus::kOk);
  a.Close();
  std::array<std::byte, 16> buf{};
  std::size_t n = 0;
  EXPECT_EQ(b.TryReceive(buf, n), SocketStatus::kOk) << "queued data is still delivered";
  EXPECT_EQ(b.Receive(buf, n, MonotonicNowNs() + 100 * kNsPerMs), SocketStatus::kClosed);
  EXPECT_EQ(b.TrySend(Msg(1)), SocketStatus::kClosed);  // EPIPE, and the process lives on
  EXPECT_EQ(b.Send(Msg(1), MonotonicNowNs() + 10 * kNsPerMs), SocketStatus::kClosed);
}

TEST(UnixSeqpacket, MessagesSentBeforeAResettingCloseAreStillDeliveredBeforeClosed) {
  auto [a, b] = SeqpacketSocket::Pair();
  ASSERT_EQ(b.TrySend(Msg(1)), SocketStatus::kOk);   // a never reads this: its close resets b
  ASSERT_EQ(a.TrySend(Msg(42)), SocketStatus::kOk);  // e.g. a shutdown command
  a.Close();
  std::array<std::byte, 16> buf{};
  std::size_t n = 0;
  ASSERT_EQ(b.TryReceive(buf, n), SocketStatus::kOk);
  EXPECT_EQ(std::to_integer<int>(buf[0]), 42);
  EXPECT_EQ(b.TryReceive(buf, n), SocketStatus::kClosed);
}

TEST(UnixSeqpacket, AFullSendQueueMakesTrySendReturnWouldBlockAndSendTimeOut) {
  auto [a, b] = SeqpacketSocket::Pair();
  ASSERT_TRUE(a.SetSendBufferBytes(4096));
  std::array<std::byte, 512> msg{};
  int sent = 0;
  SocketStatus s = SocketStatus::kOk;
  while ((s = a.TrySend(msg)) == SocketStatus::kOk && sent < 100000) ++sent;
  EXPECT_EQ(s, SocketStatus::kWouldBlock);
  EXPECT_GT(sent, 0);
  const std::int64_t start = MonotonicNowNs();
  EXPECT_EQ(a.Send(msg, start + 3 * kNsPerMs), SocketStatus::kTimeout);
  EXPECT_GE(MonotonicNowNs() - start, 3 * kNsPerMs);
  // Draining one message makes room again.
  std::array<std::byte, 512> buf{};
  std::size_t n = 0;
  for (int k = 0; k < sent; ++k) ASSERT_EQ(b.TryReceive(buf, n), SocketStatus::kOk);
  EXPECT_EQ(a.TrySend(msg), SocketStatus::kOk);
}

TEST(UnixSeqpacket, TransferCallsOnAClosedSocketReturnNotOpen) {
  SeqpacketSocket s;
  std::array<std::byte, 8> buf{};
  std::size_t n = 0;
  EXPECT_EQ(s.TrySend(buf), SocketStatus::kNotOpen);
  EXPECT_EQ(s.TryReceive(buf, n), SocketStatus::kNotOpen);
  EXPECT_EQ(s.Receive(buf, n, MonotonicNowNs()), SocketStatus::kNotOpen);
  EXPECT_FALSE(s.IsOpen());
}

TEST(UnixSeqpacket, AClientConnectsToAListenerAndBothDirectionsWork) {
  const std::string path = TempSocketPath("connect");
  SeqpacketListener listener(path);
  EXPECT_TRUE(PathExists(path));
  SeqpacketSocket client = SeqpacketSocket::Connect(path, 500 * kNsPerMs);
  SeqpacketSocket server;
  ASSERT_EQ(listener.Accept(server, MonotonicNowNs() + 500 * kNsPerMs), SocketStatus::kOk);
  ASSERT_EQ(client.TrySend(Msg(7)), SocketStatus::kOk);
  std::array<std::byte, 16> buf{};
  std::size_t n = 0;
  ASSERT_EQ(server.Receive(buf, n, MonotonicNowNs() + 100 * kNsPerMs), SocketStatus::kOk);
  EXPECT_EQ(std::to_integer<int>(buf[0]), 7);
  ASSERT_EQ(server.TrySend(Msg(8)), SocketStatus::kOk);
  ASSERT_EQ(client.Receive(buf, n, MonotonicNowNs() + 100 * kNsPerMs), SocketStatus::kOk);
  EXPECT_EQ(std::to_integer<int>(buf[0]), 8);
}

TEST(UnixSeqpacket, AcceptWithoutAClientTimesOutAndTryAcceptWouldBlock) {
  SeqpacketListener listener(TempSocketPath("accept"));
  SeqpacketSocket s;
  EXPECT_EQ(listener.TryAccept(s), SocketStatus::kWouldBlock);
  EXPECT_EQ(listener.Accept(s, MonotonicNowNs() + 2 * kNsPerMs), SocketStatus::kTimeout);
}

TEST(UnixSeqpacket, ConnectRetriesUntilTheServerAppears) {
  const std::string path = TempSocketPath("retry");
  std::thread late_server([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    SeqpacketListener listener(path);
    SeqpacketSocket s;
    listener.Accept(s, MonotonicNowNs() + 2000 * kNsPerMs);
    s.TrySend(Msg(1));
    std::array<std::byte, 8> buf{};
    std::size_t n = 0;
    s.Receive(buf, n, MonotonicNowNs() + 2000 * kNsPerMs);  // until the client closes
  });
  SeqpacketSocket client = SeqpacketSocket::Connect(path, 2000 * kNsPerMs);
  std::array<std::byte, 8> buf{};
  std::size_t n = 0;
  EXPECT_EQ(client.Receive(buf, n, MonotonicNowNs() + 1000 * kNsPerMs), SocketStatus::kOk);
  client.Close();
  late_server.join();
}

TEST(UnixSeqpacket, ConnectGivesUpAfterItsTimeoutNamingThePath) {
  const std::string path = TempSocketPath("nobody");
  const std::int64_t start = MonotonicNowNs();
  try {
    SeqpacketSocket::Connect(path, 20 * kNsPerMs);
    ADD_FAILURE() << "connected to nobody";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_GE(MonotonicNowNs() - start, 20 * kNsPerMs);
}

TEST(UnixSeqpacket, TheListenerRemovesItsSocketFileWhenDestroyed) {
  const std::string path = TempSocketPath("cleanup");
  {
    SeqpacketListener listener(path);
    EXPECT_TRUE(PathExists(path));
  }
  EXPECT_FALSE(PathExists(path));
}

TEST(UnixSeqpacket, AStaleSocketFileFromADeadServerIsReplaced) {
  const std::string path = TempSocketPath("stale");
  // What a killed server leaves behind: a socket file that refuses connections.
  const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::snprintf(addr.sun_path, sizeof(addr.sun_path), "%s", path.c_str());
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
  ::close(fd);
  ASSERT_TRUE(PathExists(path));
  SeqpacketListener listener(path);
  SeqpacketSocket client = SeqpacketSocket::Connect(path, 200 * kNsPerMs);
  EXPECT_TRUE(client.IsOpen());
}

TEST(UnixSeqpacket, ALiveServerOrARegularFileAtThePathIsNeverReplaced) {
  const std::string path = TempSocketPath("live");
  SeqpacketListener first(path);
  EXPECT_THROW(SeqpacketListener second(path), std::runtime_error);
  EXPECT_TRUE(PathExists(path)) << "the live server's socket must survive";

  const std::string file = TempSocketPath("file");
  { std::ofstream(file) << "precious"; }
  try {
    SeqpacketListener l(file);
    FAIL() << "replaced a regular file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not a socket"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(PathExists(file));
  std::remove(file.c_str());
}

TEST(UnixSeqpacket, APathTooLongForSunPathIsRefusedAtSetUp) {
  EXPECT_THROW(SeqpacketListener(std::string(200, 'x')), std::runtime_error);
  EXPECT_THROW(SeqpacketSocket::Connect(std::string(200, 'x'), kNsPerMs), std::runtime_error);
}

}  // namespace
}  // namespace bldc::transport
