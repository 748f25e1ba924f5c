// SPDX-License-Identifier: Apache-2.0
// A master built against the installed edgetrack-dev: encodes an lcmt_fused_target with the C++
// types, hands it to the fuser client and predicts the target a second later.
#include <edgetrack/fused_target_client.h>
#include <edgetrack/lcmt_fused_target.hpp>

#include <cstdio>
#include <vector>

int main() {
  edgetrack::lcmt_fused_target m{};
  m.target_id = 7;
  m.state = edgetrack::lcmt_fused_target::STATE_TRACKING;
  m.utime = 1000000;
  m.orientation_wxyz[0] = 1;
  m.position_m[0] = 0.5;
  m.velocity_mps[0] = 0.25;
  m.acceleration_noise = 1;
  m.angular_acceleration_noise = 1;
  m.acquire_measurements = 1;
  m.coast_after_us = 150000;
  m.lost_after_us = 1000000;
  std::vector<uint8_t> buffer(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(buffer.data(), 0, static_cast<int>(buffer.size()));

  edgetrack::FusedTargetClient client;
  const int rc = client.handleMessage(buffer.data(), buffer.size());
  edgetrack::FusedPrediction p;
  if (rc != 0 || !client.predict(7, 2000000, &p)) {
    std::printf("refused: %d\n", rc);
    return 1;
  }
  std::printf("x %.3f m\n", p.positionM[0]);
  return 0;
}
