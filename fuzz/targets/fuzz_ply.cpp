// PLY (ASCII and binary little-endian) through the mesh reader, from bytes.
#include "fuzz_common.h"

#include <worldgen/io/mesh_io.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    wg::io::parse_mesh(wg::fuzz::bytes(data, size), wg::io::MeshFormat::Ply, "fuzz.ply");
  } catch (const wg::InputError& e) {
    wg::fuzz::check_refusal(e, "fuzz.ply");
  }
  return 0;
}
