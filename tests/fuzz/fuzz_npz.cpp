// .npz archives (zip of .npy entries), and the body model and pose prior stored in them.
#include "fuzz_support.h"
#include "hmr/body/model_npz.h"
#include "hmr/io/npy.h"
#include "hmr/solve/pose_prior.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = hmr::fuzz::writeScratch("fuzz.npz", data, size);
  hmr::fuzz::acceptBadInput([&] { (void)hmr::readNpz(path, std::uint64_t{64} << 20); });
  hmr::fuzz::acceptBadInput([&] { (void)hmr::loadBodyModel(path); });
  hmr::fuzz::acceptBadInput([&] { (void)hmr::PosePrior::load(path); });
  return 0;
}
