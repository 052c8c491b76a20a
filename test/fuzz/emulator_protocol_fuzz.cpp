// Fuzz target: the emulator wire format (bldc/wire/emulator_protocol.hpp). The input is one
// received SOCK_SEQPACKET message, decoded as a header and as each frame type. Decode must
// never read outside the message; a message that decodes as a type re-encodes to the very same
// bytes (the format carries doubles bit for bit, so nothing may be normalised on the way); at
// most one frame type accepts a message, and only the one its header names.

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <type_traits>
#include <vector>

#include "bldc/wire/emulator_protocol.hpp"
#include "fuzz_support.hpp"

namespace bldc::wire {
namespace {

template <typename Frame, std::size_t N>
bool DecodeReencode(std::span<const std::byte> bytes) {
  Frame f{};
  if (Decode(bytes, f) != DecodeStatus::kOk) return false;
  BLDC_FUZZ_CHECK(bytes.size() == N);
  std::array<std::byte, N> again{};
  Encode(f, std::span<std::byte, N>(again));
  std::array<std::byte, N> received{};
  std::memcpy(received.data(), bytes.data(), N);
  // A Hello carries no sequence (the encoder sends 0 and the decoder ignores the field).
  if constexpr (std::is_same_v<Frame, HelloFrame>) {
    std::memset(received.data() + kFrameHeaderBytes - 8, 0, 8);
  }
  BLDC_FUZZ_CHECK(received == again);
  return true;
}

}  // namespace
}  // namespace bldc::wire

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace bldc::wire;
  // An exact-size heap copy: ASan then catches a read one byte past the message.
  const std::vector<std::byte> copy(reinterpret_cast<const std::byte*>(data),
                                    reinterpret_cast<const std::byte*>(data) + size);
  const std::span<const std::byte> bytes(copy.data(), copy.size());

  FrameHeader h{};
  const DecodeStatus hs = DecodeHeader(bytes, h);
  const bool hello = DecodeReencode<HelloFrame, kHelloFrameBytes>(bytes);
  const bool command = DecodeReencode<CommandFrame, kCommandFrameBytes>(bytes);
  const bool sample = DecodeReencode<SampleFrame, kSampleFrameBytes>(bytes);
  BLDC_FUZZ_CHECK(static_cast<int>(hello) + static_cast<int>(command) + static_cast<int>(sample) <=
                  1);
  if (hello || command || sample) {
    BLDC_FUZZ_CHECK(hs == DecodeStatus::kOk);
    BLDC_FUZZ_CHECK(h.length_bytes == size);
    BLDC_FUZZ_CHECK((h.type == FrameType::kHello) == hello);
    BLDC_FUZZ_CHECK((h.type == FrameType::kCommand) == command);
    BLDC_FUZZ_CHECK((h.type == FrameType::kSample) == sample);
  }
  return 0;
}
