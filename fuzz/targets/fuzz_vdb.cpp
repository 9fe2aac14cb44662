// The whole untrusted .vdb import: the header checks, then OpenVDB's reader in a child
// process (one fork per input: slow, and the child's coverage is not seen). What must hold:
// this process gets grids or an InputError, whatever the child died of.
#include "fuzz_common.h"

#include <worldgen/volume/grids_impl.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = wg::fuzz::input_file(wg::fuzz::bytes(data, size), ".vdb");
  try {
    wg::volume::read_untrusted_vdb(path, nullptr, uint64_t(256) << 20);
  } catch (const wg::InputError& e) {
    wg::fuzz::check_refusal(e, path.string());
  }
  return 0;
}
