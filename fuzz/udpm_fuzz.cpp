// SPDX-License-Identifier: Apache-2.0
// The udpm:// receiver's datagram parser and fragment reassembly (UdpmReassembler: monitor, the
// fuser, its client, edgetrack extrinsics) on arbitrary datagrams. An input is a sequence of
// datagrams, each a 2-byte little-endian length, a sender byte (one of four senders) and the
// bytes; what it dispatches is decoded as the fuser and monitor would. The reassembler lives for
// one input, so fragments of several datagrams meet.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "fuzz/fuzz_check.h"
#include "transport/decode.h"
#include "transport/udpm_receiver.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  edgetrack::UdpmReassembler dut;
  dut.subscribe(".*", [](const char* channel, const uint8_t* bytes, std::size_t n, int64_t) {
    edgetrack::fuzz::check(channel != nullptr && std::strlen(channel) < 1 << 16,
                           "a dispatched channel name is not a short string");
    edgetrack::lcmt_pose pose;
    edgetrack::lcmt_fused_target fused;
    edgetrack::decode(bytes, n, &pose);
    edgetrack::decode(bytes, n, &fused);
  });
  std::size_t i = 0;
  int64_t t = 0;
  while (i + 3 <= size) {
    const std::size_t n = data[i] | data[i + 1] << 8;
    const uint8_t sender = data[i + 2] & 3;
    i += 3;
    const std::size_t take = n < size - i ? n : size - i;
    dut.feed(data + i, take, 0x0a000001u + sender, static_cast<uint16_t>(7667 + sender), ++t);
    i += take;
  }
  return 0;
}
