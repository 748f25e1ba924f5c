// SPDX-License-Identifier: Apache-2.0
// transport/decode on arbitrary bytes, every message type on every input (monitor, spy, log2csv
// and the fuser decode whatever arrives on a channel). A message decode() accepts must encode back
// to exactly the bytes it came from: the types are fixed-size, so anything else means a field was
// read from the wrong place or a contract check let a value through that LCM rewrote.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "fuzz/fuzz_check.h"
#include "transport/decode.h"

namespace {

template <typename Message>
void decodeOne(const uint8_t* data, std::size_t size, const char* type) {
  // Copied so that the buffer ends exactly where its heap block does.
  const std::vector<uint8_t> bytes(data, data + size);
  Message m{};
  if (edgetrack::decode(bytes.data(), bytes.size(), &m) != 0) return;
  std::vector<uint8_t> again(static_cast<std::size_t>(m.getEncodedSize()));
  const int n = m.encode(again.data(), 0, static_cast<int>(again.size()));
  edgetrack::fuzz::check(n == static_cast<int>(size) && std::memcmp(again.data(), data, size) == 0,
                         "a decoded message does not encode back to its bytes", type);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  decodeOne<edgetrack::lcmt_pose>(data, size, "lcmt_pose");
  decodeOne<edgetrack::lcmt_status>(data, size, "lcmt_status");
  decodeOne<edgetrack::lcmt_truth>(data, size, "lcmt_truth");
  decodeOne<edgetrack::lcmt_fused_target>(data, size, "lcmt_fused_target");
  decodeOne<edgetrack::lcmt_fusion_status>(data, size, "lcmt_fusion_status");
  // A null buffer is refused whatever the size says.
  edgetrack::lcmt_pose m{};
  edgetrack::fuzz::check(edgetrack::decode(nullptr, size, &m) != 0, "decode accepted null data");
  return 0;
}
