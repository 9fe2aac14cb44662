// Mesh input for `[[object]] shape = "mesh"`: PLY (ASCII and binary little-endian) and OBJ.
// No library in the stack reads meshes; these readers take the common subsets and reject the
// rest with a message naming the file and the line (ASCII) or element (binary). The bytes
// are hostile until checked: numbers are parsed with std::from_chars and range checks (never
// a stream's silent failure or std::stoll's exception), a count is checked against what the
// rest of the file can hold before anything is allocated for it, and outside text is quoted
// (core/message.h) in messages.
#include <worldgen/io/mesh_io.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <new>
#include <optional>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include <worldgen/core/error.h>
#include <worldgen/core/message.h>

namespace wg::io {

namespace fs = std::filesystem;

namespace {

constexpr uint64_t kMaxVertices = std::numeric_limits<uint32_t>::max();  // indices are 32-bit

struct Source {
  std::string name;  // the file, as messages name it
  [[noreturn]] void bad(const std::string& what) const { throw InputError(fmt::format("{}: {}", name, what)); }
  [[noreturn]] void bad_line(size_t line, const std::string& what) const { bad(fmt::format("line {}: {}", line, what)); }
};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// Whitespace-separated tokens of a text, line by line.
struct Tokens {
  std::string_view text;
  size_t at = 0;
  size_t line = 1;

  // The next token on the current line, empty at its end.
  std::string_view next_in_line() {
    while (at < text.size() && is_space(text[at])) ++at;
    const size_t start = at;
    while (at < text.size() && !is_space(text[at]) && text[at] != '\n') ++at;
    return text.substr(start, at - start);
  }
  // The next token anywhere (lines crossed), empty at the end of the text.
  std::string_view next() {
    for (;;) {
      std::string_view t = next_in_line();
      if (!t.empty() || at >= text.size()) return t;
      ++at;  // the '\n'
      ++line;
    }
  }
  // The rest of the current line, and on to the next.
  std::string_view rest_of_line() {
    const size_t start = at;
    while (at < text.size() && text[at] != '\n') ++at;
    std::string_view r = text.substr(start, at - start);
    if (at < text.size()) {
      ++at;
      ++line;
    }
    return r;
  }
  bool done() const { return at >= text.size(); }
};

// A whole token as a finite double / an integer, or nothing.
std::optional<double> to_double(std::string_view t) {
  double v = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec != std::errc() || end != t.data() + t.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<int64_t> to_int(std::string_view t) {
  if (!t.empty() && t[0] == '+') t.remove_prefix(1);
  int64_t v = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec != std::errc() || end != t.data() + t.size() || t.empty()) return std::nullopt;
  return v;
}

// A coordinate read as double, stored as float: out of float's range is an error, not UB.
float to_coordinate(const Source& s, double v, const std::string& where) {
  if (!(std::fabs(v) <= double(std::numeric_limits<float>::max())))
    s.bad(fmt::format("{}: coordinate {} is outside the range of a 32-bit float", where, v));
  return float(v);
}

void check_indices(const Source& s, const TriangleMesh& m, bool need_faces = true) {
  for (uint32_t i : m.indices)
    if (i >= m.positions.size()) s.bad(fmt::format("face index {} out of range (the mesh has {} vertices)", i, m.positions.size()));
  if (need_faces && m.indices.empty()) s.bad("the mesh has no faces");
}

void fan(std::vector<uint32_t>& out, const std::vector<uint32_t>& poly) {
  for (size_t k = 2; k < poly.size(); ++k) out.insert(out.end(), {poly[0], poly[k - 1], poly[k]});
}

// ---- PLY --------------------------------------------------------------------------------

enum class PlyType { I8, U8, I16, U16, I32, U32, F32, F64 };

std::optional<PlyType> ply_type(std::string_view t) {
  if (t == "char" || t == "int8") return PlyType::I8;
  if (t == "uchar" || t == "uint8") return PlyType::U8;
  if (t == "short" || t == "int16") return PlyType::I16;
  if (t == "ushort" || t == "uint16") return PlyType::U16;
  if (t == "int" || t == "int32") return PlyType::I32;
  if (t == "uint" || t == "uint32") return PlyType::U32;
  if (t == "float" || t == "float32") return PlyType::F32;
  if (t == "double" || t == "float64") return PlyType::F64;
  return std::nullopt;
}

size_t type_size(PlyType t) {
  switch (t) {
    case PlyType::I8: case PlyType::U8: return 1;
    case PlyType::I16: case PlyType::U16: return 2;
    case PlyType::I32: case PlyType::U32: case PlyType::F32: return 4;
    case PlyType::F64: return 8;
  }
  return 8;
}

bool is_integer_type(PlyType t) { return t != PlyType::F32 && t != PlyType::F64; }

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::F32;
  std::optional<PlyType> count_type;  // set for lists
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> props;
};

// Binary little-endian values, bounds-checked.
struct Bytes {
  std::string_view data;
  size_t at = 0;
  size_t left() const { return data.size() - at; }
  template <class T>
  double get() {
    T x;
    std::memcpy(&x, data.data() + at, sizeof x);
    at += sizeof x;
    return double(x);
  }
  double read(PlyType t) {
    switch (t) {
      case PlyType::I8: return get<int8_t>();
      case PlyType::U8: return get<uint8_t>();
      case PlyType::I16: return get<int16_t>();
      case PlyType::U16: return get<uint16_t>();
      case PlyType::I32: return get<int32_t>();
      case PlyType::U32: return get<uint32_t>();
      case PlyType::F32: return get<float>();
      case PlyType::F64: return get<double>();
    }
    return 0;
  }
};

TriangleMesh parse_ply(const Source& s, std::string_view bytes, bool need_faces = true) {
  Tokens head{bytes};
  if (head.next_in_line() != "ply") s.bad("not a PLY file (no 'ply' on its first line)");
  head.rest_of_line();
  std::string format;
  std::vector<PlyElement> elements;
  bool ended = false;
  while (!head.done()) {
    const size_t line = head.line;
    const std::string_view word = head.next_in_line();
    if (word == "format") {
      format = std::string(head.next_in_line());
    } else if (word == "element") {
      PlyElement e;
      e.name = std::string(head.next_in_line());
      const std::string_view c = head.next_in_line();
      const auto n = to_int(c);
      if (e.name.empty() || !n || *n < 0) s.bad_line(line, fmt::format("element '{}' needs a count ≥ 0, not '{}'", quote(e.name), quote(c)));
      e.count = uint64_t(*n);
      elements.push_back(std::move(e));
    } else if (word == "property") {
      if (elements.empty()) s.bad_line(line, "property before any element");
      PlyProperty pr;
      std::string_view t = head.next_in_line();
      if (t == "list") {
        const std::string_view ct = head.next_in_line();
        pr.count_type = ply_type(ct);
        if (!pr.count_type || !is_integer_type(*pr.count_type))
          s.bad_line(line, fmt::format("a list's count type must be an integer type, not '{}'", quote(ct)));
        t = head.next_in_line();
      }
      const auto type = ply_type(t);
      if (!type) s.bad_line(line, fmt::format("unknown PLY property type '{}' (char, uchar, short, ushort, int, uint, float, double)", quote(t)));
      pr.type = *type;
      pr.name = std::string(head.next_in_line());
      if (pr.name.empty()) s.bad_line(line, "property without a name");
      elements.back().props.push_back(std::move(pr));
    } else if (word == "end_header") {
      head.rest_of_line();
      ended = true;
      break;
    } else if (word != "comment" && word != "obj_info" && !word.empty()) {
      s.bad_line(line, fmt::format("unknown PLY header keyword '{}'", quote(word)));
    }
    head.rest_of_line();
  }
  if (!ended) s.bad("the PLY header has no end_header");
  if (format != "ascii" && format != "binary_little_endian")
    s.bad(fmt::format("PLY format '{}' is not supported (ascii, binary_little_endian)", quote(format)));
  const bool binary = format == "binary_little_endian";
  const std::string_view body = bytes.substr(head.at);

  // Counts the file cannot hold are refused before anything is allocated: a binary record
  // takes at least its scalars' and list counts' bytes, an ASCII value at least two.
  {
    uint64_t need = 0;
    for (const PlyElement& e : elements) {
      if (e.count > 0 && e.props.empty()) s.bad(fmt::format("element '{}' has {} records but no properties", quote(e.name), e.count));
      uint64_t record = 0;
      for (const PlyProperty& pr : e.props) record += binary ? type_size(pr.count_type.value_or(pr.type)) : 2;
      if (record == 0) continue;
      if (e.count > (uint64_t(body.size()) + 1) / record)
        s.bad(fmt::format("element '{}' claims {} records, more than the file's {} bytes after the header can hold", quote(e.name), e.count,
                          body.size()));
      need += e.count * record;
      if (need > uint64_t(body.size()) + 1)
        s.bad(fmt::format("the elements claim more records than the file's {} bytes after the header can hold", body.size()));
      if (e.name == "vertex" && e.count > kMaxVertices) s.bad(fmt::format("{} vertices: at most {} are supported", e.count, kMaxVertices));
    }
  }

  Bytes bin{body};
  Tokens text{body};
  text.line = head.line;
  TriangleMesh m;
  std::vector<double> vals;
  std::vector<uint32_t> poly;
  for (const PlyElement& e : elements) {
    const bool vertex = e.name == "vertex", face = e.name == "face";
    int ix = -1, iy = -1, iz = -1, inx = -1, iny = -1, inz = -1;
    for (size_t k = 0; k < e.props.size(); ++k) {
      const auto& n = e.props[k].name;
      if (e.props[k].count_type) continue;
      if (n == "x") ix = int(k);
      else if (n == "y") iy = int(k);
      else if (n == "z") iz = int(k);
      else if (n == "nx") inx = int(k);
      else if (n == "ny") iny = int(k);
      else if (n == "nz") inz = int(k);
    }
    if (vertex && (ix < 0 || iy < 0 || iz < 0)) s.bad("vertex element without scalar x, y, z properties");
    const bool normals = vertex && inx >= 0 && iny >= 0 && inz >= 0;
    if (vertex) {
      m.positions.reserve(size_t(e.count));
      if (normals) m.normals.reserve(size_t(e.count));
    }
    const auto where = [&](uint64_t r) {
      return binary ? fmt::format("element '{}' {}", quote(e.name), r) : fmt::format("line {}", text.line);
    };
    // one value of type t: binary bounds-checked, ASCII a whole finite number
    const auto value = [&](PlyType t, uint64_t r) -> double {
      if (binary) {
        if (bin.left() < type_size(t)) s.bad(fmt::format("{}: the file ends inside it", where(r)));
        const double v = bin.read(t);
        if (!std::isfinite(v)) s.bad(fmt::format("{}: a value is not a finite number", where(r)));
        return v;
      }
      const std::string_view tok = text.next();
      if (tok.empty()) s.bad(fmt::format("{}: the file ends inside element '{}' {}", where(r), quote(e.name), r));
      const auto v = to_double(tok);
      if (!v) s.bad(fmt::format("{}: '{}' is not a number", where(r), quote(tok)));
      if (is_integer_type(t) && *v != std::floor(*v)) s.bad(fmt::format("{}: '{}' is not an integer", where(r), quote(tok)));
      return *v;
    };
    for (uint64_t r = 0; r < e.count; ++r) {
      vals.clear();
      poly.clear();
      for (const PlyProperty& pr : e.props) {
        if (pr.count_type) {
          const double nd = value(*pr.count_type, r);
          const uint64_t left = binary ? bin.left() / type_size(pr.type) : (text.text.size() - text.at + 1) / 2;
          if (nd < 0 || nd > double(left)) s.bad(fmt::format("{}: a list of {} values, more than the rest of the file holds", where(r), nd));
          const bool indices = face && (pr.name == "vertex_indices" || pr.name == "vertex_index");
          for (uint64_t k = 0, n = uint64_t(nd); k < n; ++k) {
            const double v = value(pr.type, r);
            if (!indices) continue;
            if (v < 0 || v >= double(kMaxVertices) || v != std::floor(v)) s.bad(fmt::format("{}: face index {} is not a vertex index", where(r), v));
            poly.push_back(uint32_t(v));
          }
          vals.push_back(0.0);
        } else {
          vals.push_back(value(pr.type, r));
        }
      }
      if (vertex) {
        const std::string at = where(r);
        m.positions.emplace_back(to_coordinate(s, vals[size_t(ix)], at), to_coordinate(s, vals[size_t(iy)], at),
                                 to_coordinate(s, vals[size_t(iz)], at));
        if (normals)
          m.normals.emplace_back(to_coordinate(s, vals[size_t(inx)], at), to_coordinate(s, vals[size_t(iny)], at),
                                 to_coordinate(s, vals[size_t(inz)], at));
      } else if (face) {
        fan(m.indices, poly);
      }
    }
  }
  check_indices(s, m, need_faces);
  return m;
}

// ---- OBJ --------------------------------------------------------------------------------

// One index of a face corner (1-based, negative from the end) resolved against `n` items;
// nothing for an empty field (v//n has no texture index).
std::optional<uint32_t> obj_index(const Source& s, size_t line, std::string_view field, std::string_view token, size_t n,
                                  const char* what) {
  if (field.empty()) return std::nullopt;
  const auto v = to_int(field);
  if (!v) s.bad_line(line, fmt::format("bad face index '{}' (v, v/t, v//n or v/t/n with integers)", quote(token)));
  int64_t i = *v;
  if (i < 0 && i >= -int64_t(n)) i += int64_t(n) + 1;
  if (i < 1 || i > int64_t(n))
    s.bad_line(line, n == 0 ? fmt::format("{} index {} out of range (there are none before this line)", what, *v)
                            : fmt::format("{} index {} out of range (1 to {}, or -1 to -{})", what, *v, n, n));
  return uint32_t(i - 1);
}

TriangleMesh parse_obj(const Source& s, std::string_view bytes) {
  TriangleMesh m;
  std::vector<Vec3f> vn;
  std::vector<int64_t> vn_of_vertex;
  std::vector<uint32_t> poly;
  size_t texcoords = 0;
  Tokens t{bytes};
  while (!t.done()) {
    const size_t line = t.line;
    const std::string_view word = t.next_in_line();
    const auto three = [&](const char* what) {
      double c[3];
      for (double& x : c) {
        const std::string_view tok = t.next_in_line();
        const auto v = to_double(tok);
        if (!v) s.bad_line(line, fmt::format("bad {}: '{}' is not a number", what, quote(tok)));
        x = *v;
      }
      const std::string where = fmt::format("line {}", line);
      return Vec3f(to_coordinate(s, c[0], where), to_coordinate(s, c[1], where), to_coordinate(s, c[2], where));
    };
    if (word == "v") {
      if (m.positions.size() >= kMaxVertices) s.bad_line(line, fmt::format("more than {} vertices", kMaxVertices));
      m.positions.push_back(three("vertex"));
    } else if (word == "vn") {
      vn.push_back(three("normal"));
    } else if (word == "vt") {
      ++texcoords;
    } else if (word == "f") {
      poly.clear();
      for (std::string_view tok = t.next_in_line(); !tok.empty(); tok = t.next_in_line()) {
        std::string_view fields[3];
        size_t nf = 0;
        size_t from = 0;
        for (;;) {
          const size_t slash = tok.find('/', from);
          if (nf == 3) s.bad_line(line, fmt::format("bad face index '{}' (v, v/t, v//n or v/t/n)", quote(tok)));
          fields[nf++] = tok.substr(from, slash == std::string_view::npos ? std::string_view::npos : slash - from);
          if (slash == std::string_view::npos) break;
          from = slash + 1;
        }
        bool ok = !fields[0].empty() && !(nf >= 2 && fields[nf - 1].empty());
        for (size_t k = 0; k < nf && ok; ++k) ok = fields[k].empty() || to_int(fields[k]).has_value();
        if (!ok) s.bad_line(line, fmt::format("bad face index '{}' (v, v/t, v//n or v/t/n with integers)", quote(tok)));
        const uint32_t vi = *obj_index(s, line, fields[0], tok, m.positions.size(), "vertex");
        if (nf >= 2) obj_index(s, line, fields[1], tok, texcoords, "texture coordinate");
        if (nf == 3) {
          if (const auto ni = obj_index(s, line, fields[2], tok, vn.size(), "normal")) {
            vn_of_vertex.resize(m.positions.size(), -1);
            vn_of_vertex[vi] = *ni;
          }
        }
        poly.push_back(vi);
      }
      if (poly.size() < 3) s.bad_line(line, "a face needs three vertices");
      fan(m.indices, poly);
    }
    t.rest_of_line();
  }
  if (!vn_of_vertex.empty()) {
    vn_of_vertex.resize(m.positions.size(), -1);
    m.normals.resize(m.positions.size());
    for (size_t i = 0; i < m.positions.size(); ++i)
      m.normals[i] = vn_of_vertex[i] >= 0 ? vn[size_t(vn_of_vertex[i])] : Vec3f(0, 1, 0);
  }
  check_indices(s, m);
  return m;
}

}  // namespace

TriangleMesh parse_mesh(std::string_view bytes, MeshFormat format, const std::string& name) {
  const Source s{name};
  try {
    return format == MeshFormat::Ply ? parse_ply(s, bytes) : parse_obj(s, bytes);
  } catch (const std::bad_alloc&) {
    s.bad("too large or corrupt (out of memory while reading it)");
  } catch (const std::length_error&) {
    s.bad("too large or corrupt (out of memory while reading it)");
  }
}

namespace {

std::string read_bytes(const Source& s, const fs::path& path) {
  std::string bytes;
  try {
    std::ifstream in(path, std::ios::binary);
    if (!in) s.bad("cannot open it");
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (in.bad()) s.bad("cannot read it");
  } catch (const std::bad_alloc&) {
    s.bad("too large to read into memory");
  }
  return bytes;
}

}  // namespace

std::vector<Vec3f> read_ply_points(const fs::path& path) {
  const Source s{path.string()};
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) s.bad(fs::exists(path, ec) ? "not a regular file" : "no such file");
  if (path.extension() != ".ply") s.bad("points are read from .ply files");
  const std::string bytes = read_bytes(s, path);
  try {
    return parse_ply(s, bytes, false).positions;
  } catch (const std::bad_alloc&) {
    s.bad("too large or corrupt (out of memory while reading it)");
  }
}

TriangleMesh read_mesh(const fs::path& path) {
  const Source s{path.string()};
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) s.bad(fs::exists(path, ec) ? "not a regular file" : "no such file");
  const auto ext = path.extension().string();
  if (ext != ".ply" && ext != ".obj") s.bad("meshes are read from .ply or .obj files");
  const std::string bytes = read_bytes(s, path);
  return parse_mesh(bytes, ext == ".ply" ? MeshFormat::Ply : MeshFormat::Obj, s.name);
}

}  // namespace wg::io
