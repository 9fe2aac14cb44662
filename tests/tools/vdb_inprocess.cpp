// Reads a .vdb file the unguarded way, in this process, with OpenVDB alone: open, every
// grid's metadata, every grid. Exit 0 when OpenVDB read it, 2 when it threw; a corrupt file
// that crashes OpenVDB's reader ends this process with the signal. The regression tests of
// the isolated reader use it to show that each kept input really is one OpenVDB's own reader
// dies of (tests/cli/test_hostile.py), while `worldgen` exits 2 on it.
#include <cstdio>
#include <exception>

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: wg_vdb_inprocess FILE.vdb\n");
    return 64;
  }
  openvdb::initialize();
  try {
    openvdb::io::File in(argv[1]);
    in.open(false);
    in.readAllGridMetadata();
    for (auto it = in.beginName(); it != in.endName(); ++it) in.readGrid(it.gridName());
    in.close();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%.200s\n", e.what());
    return 2;
  }
  return 0;
}
