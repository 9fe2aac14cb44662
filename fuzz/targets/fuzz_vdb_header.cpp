// The checks made of a .vdb file before any OpenVDB reader sees it (volume/vdb_isolated.cpp),
// in this process: fast, so the campaign reaches deep into the header layout.
#include "fuzz_common.h"

#include <worldgen/volume/grids_impl.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    wg::volume::check_vdb_header(wg::fuzz::bytes(data, size), "fuzz.vdb");
  } catch (const wg::InputError& e) {
    wg::fuzz::check_refusal(e, "fuzz.vdb");
  }
  return 0;
}
