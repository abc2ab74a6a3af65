// Writes the can_frames seed corpus (tests/fuzz/corpus/can_frames) with the project's own
// encoder, so every seed frame carries a correct E2E CRC. Run once after a protocol change:
//   build/fuzz/tests/fuzz/make_can_seeds tests/fuzz/corpus/can_frames
// Record format: fuzz_can_frames.cpp.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "firmware/can/bus_layout.hpp"
#include "firmware/can/cia402.hpp"
#include "firmware/can/codec.hpp"

namespace {

using namespace needle::can;

struct Seed {
  std::vector<std::uint8_t> bytes;
  explicit Seed(std::uint8_t mode) { bytes.push_back(mode); }
  void frame(const CanFrame& f, std::uint8_t side = 0) {
    bytes.push_back(static_cast<std::uint8_t>(f.id & 0xFF));
    bytes.push_back(static_cast<std::uint8_t>(f.id >> 8));
    bytes.push_back(static_cast<std::uint8_t>((side << 4) | (f.length & 0x0F)));
    for (std::uint8_t i = 0; i < f.length && i < kMaxDataLength; ++i) bytes.push_back(f.data[i]);
  }
  template <class M>
  void message(const M& m, std::uint8_t side = 0) {
    CanFrame f;
    if (encode(m, f) != CodecStatus::kOk) {
      std::fprintf(stderr, "seed message does not encode\n");
      std::exit(1);
    }
    frame(f, side);
  }
  void reset_assembler() {
    bytes.push_back(0xFF);
    bytes.push_back(0xFF);
    bytes.push_back(0);
  }
  void write(const std::string& dir, const std::string& name) const {
    std::ofstream out(dir + "/" + name, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
  }
};

void tracker_sample(Seed& s, std::uint32_t t_us, std::uint8_t seq, double x, double qw, double qx) {
  s.message(TrackerHeader{t_us, tracker_flags::kPoseValid, 1e-4, seq});
  s.message(TrackerPositionXy{x, 0.2, seq});
  s.message(TrackerPositionZQw{0.3, qw, seq});
  s.message(TrackerQuaternionXyz{qx, 0.0, 0.0, seq});
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTPUT_DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  using cia301::NmtCommand;
  using cia301::NmtState;
  namespace cw = cia402::cw;

  {  // One control cycle of the whole arm: SYNC, seven commands, fourteen feedback frames.
    Seed s(0);
    s.message(SyncMessage{7});
    for (std::uint8_t n = kFirstDriveNode; n <= kLastDriveNode; ++n) {
      s.message(DriveTorqueCommand{n, cw::kCmdEnableOperation, 1.5 * n - 5.0, 7});
      s.message(DriveMotionFeedback{n, 0.1 * n, -0.2, 7});
      s.message(DriveStatusFeedback{n, 0x1637, 2.0, 10, 0, 7});
    }
    s.message(DrivePositionCommand{3, cw::kCmdEnableOperation, -1.25, 8});
    s.write(dir, "drive_cycle.bin");
  }
  {  // Tracker: complete samples, a duplicate, a lost frame, a gap, time going back, a reset.
    Seed s(0);
    tracker_sample(s, 1000, 1, 0.1, 1.0, 0.0);
    tracker_sample(s, 17667, 2, 0.1001, 0.7071, 0.7071);
    s.message(TrackerPositionXy{0.1, 0.2, 2});  // duplicate of a delivered sample
    s.message(
        TrackerHeader{34333, tracker_flags::kPoseValid | tracker_flags::kPartlyOccluded, 2e-4, 3});
    tracker_sample(s, 51000, 5, 0.1002, 1.0, 0.0);  // sample 3 incomplete, 4 missing
    tracker_sample(s, 40000, 6, 0.1002, 1.0, 0.0);  // timestamp backwards
    tracker_sample(s, 60000, 7, 0.1002, 0.9, 0.0);  // |q| != 1
    s.reset_assembler();
    tracker_sample(s, 70000, 8, -0.5, 1.0, 0.0);
    s.write(dir, "tracker_samples.bin");
  }
  {  // Start-up traffic: NMT, SDO expedited transfers, abort, heartbeats, EMCY.
    Seed s(0);
    s.message(NmtMessage{NmtCommand::kResetCommunication, 0});
    s.message(HeartbeatMessage{3, NmtState::kBootUp});
    s.message(HeartbeatMessage{kTrackerNode, NmtState::kPreOperational});
    s.message(SdoRequest{3, SdoRequest::Kind::kUpload, 0x1000, 0, 0, 0});
    s.message(SdoResponse{3, SdoResponse::Kind::kUploadData, 0x1000, 0, 4,
                          cia402::kDeviceTypeServoDrive});
    s.message(SdoRequest{3, SdoRequest::Kind::kDownload, 0x1017, 0, 2, 100});
    s.message(SdoResponse{3, SdoResponse::Kind::kDownloadAck, 0x1017, 0, 0, 0});
    s.message(SdoRequest{5, SdoRequest::Kind::kDownload, 0x6060, 0, 1, 10});
    s.message(
        SdoResponse{5, SdoResponse::Kind::kAbort, 0x6060, 0, 0, cia301::sdo::kAbortValueRange});
    s.message(NmtMessage{NmtCommand::kStart, 0});
    s.message(HeartbeatMessage{kMasterNode, NmtState::kOperational});
    s.message(EmergencyMessage{4, cia301::emcy::kHeartbeatError, 0x11, {1, 2, 3, 4, 5}});
    s.write(dir, "startup.bin");
  }
  {  // CiA 402 walk of drive 2: shutdown, switch on, enable, quick stop, fault and reset.
    Seed s(0);
    const std::uint16_t words[] = {
        cw::kCmdShutdown,       cw::kCmdSwitchOn, cw::kCmdEnableOperation, cw::kCmdQuickStop,
        cw::kCmdDisableVoltage, cw::kCmdShutdown, cw::kCmdEnableOperation};
    std::uint8_t sync = 1;
    for (std::uint16_t w : words) {
      s.message(SyncMessage{sync}, 1);
      s.message(DriveTorqueCommand{2, w, 0.0, sync});
      s.message(DriveStatusFeedback{2, 0x0237, 0.0, 10, 0, sync},
                static_cast<std::uint8_t>(sync & 0xF));
      sync = cia301::next_sync_counter(sync);
    }
    s.message(EmergencyMessage{2, cia301::emcy::kFollowingError, 0x01, {}});
    s.message(SyncMessage{sync}, 1);
    s.message(DriveTorqueCommand{2, cw::kCmdFaultReset, 0.0, sync});
    s.message(DriveStatusFeedback{2, 0x0208, 0.0, 10, 1, sync}, 2);
    s.write(dir, "cia402_walk.bin");
  }
  {  // Malformed: wrong length, bad CRC, unknown and 29-bit identifiers, DLC above 8; mode 1
     // (seal the CRC) so the value checks behind it are reached.
    Seed s(1);
    CanFrame f;
    encode(DriveMotionFeedback{1, 3.0, 9.9, 240}, f);
    s.frame(f);
    f.data[3] = 0x7F;  // position out of range once the CRC is sealed again
    s.frame(f);
    f.length = 7;
    s.frame(f);
    encode(TrackerPositionZQw{0.3, 1.0, 9}, f);
    f.data[5] = 1;  // reserved byte
    s.frame(f);
    CanFrame unknown;
    unknown.id = 0x123;
    unknown.length = 3;
    s.frame(unknown);
    unknown.id = 0x7FF0;
    s.frame(unknown);
    unknown.id = 0x77F;
    unknown.length = 15;
    s.frame(unknown);
    s.write(dir, "malformed_sealed.bin");
  }
  return 0;
}
