#include <worldgen/geometry/geometry.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <embree3/rtcore.h>
#include <fmt/format.h>

#include <worldgen/core/error.h>

namespace wg::geometry {

namespace {

// Embree calls this from inside its C API: record the error, never throw through it.
void on_embree_error(void* user, RTCError code, const char* str) {
  auto* error = static_cast<std::string*>(user);
  if (error->empty()) *error = fmt::format("Embree error {}: {}", int(code), str ? str : "");
}

struct Plane {
  Vec3f point, normal;  // unit normal
};

// user geometry: one infinite plane per geometry, intersected analytically in double
void plane_bounds(const RTCBoundsFunctionArguments* args) {
  constexpr float kBig = 1e7f;  // finite bounds for the BVH; the test itself is unbounded
  args->bounds_o->lower_x = args->bounds_o->lower_y = args->bounds_o->lower_z = -kBig;
  args->bounds_o->upper_x = args->bounds_o->upper_y = args->bounds_o->upper_z = kBig;
}

bool plane_t(const Plane& p, float ox, float oy, float oz, float dx, float dy, float dz, float tnear, float tfar, float& t) {
  const Vec3d n(p.normal), q(p.point), o(ox, oy, oz), d(dx, dy, dz);
  const double denom = dot(n, d);
  if (std::fabs(denom) < 1e-12) return false;
  const double tt = dot(n, q - o) / denom;
  if (!(tt > double(tnear) && tt < double(tfar))) return false;
  t = float(tt);
  return true;
}

void plane_intersect(const RTCIntersectFunctionNArguments* args) {
  if (!args->valid[0]) return;
  const auto* p = static_cast<const Plane*>(args->geometryUserPtr);
  auto* rh = reinterpret_cast<RTCRayHit*>(args->rayhit);
  float t;
  if (!plane_t(*p, rh->ray.org_x, rh->ray.org_y, rh->ray.org_z, rh->ray.dir_x, rh->ray.dir_y, rh->ray.dir_z, rh->ray.tnear, rh->ray.tfar, t)) return;
  rh->ray.tfar = t;
  rh->hit.Ng_x = p->normal.x;
  rh->hit.Ng_y = p->normal.y;
  rh->hit.Ng_z = p->normal.z;
  rh->hit.u = rh->hit.v = 0.0f;
  rh->hit.primID = args->primID;
  rh->hit.geomID = args->geomID;
  rh->hit.instID[0] = args->context->instID[0];
}

void plane_occluded(const RTCOccludedFunctionNArguments* args) {
  if (!args->valid[0]) return;
  const auto* p = static_cast<const Plane*>(args->geometryUserPtr);
  auto* ray = reinterpret_cast<RTCRay*>(args->ray);
  float t;
  if (plane_t(*p, ray->org_x, ray->org_y, ray->org_z, ray->dir_x, ray->dir_y, ray->dir_z, ray->tnear, ray->tfar, t))
    ray->tfar = -std::numeric_limits<float>::infinity();
}

}  // namespace

struct GeometryScene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  struct Object {
    int32_t material;
    std::vector<Vec3f> normals;  // per vertex, for meshes with normals
    std::vector<uint32_t> indices;
  };
  std::vector<Object> objects;  // by geometry id
  std::vector<std::unique_ptr<Plane>> planes;
  std::string error;
  bool committed = false;

  unsigned attach(RTCGeometry g) {
    rtcCommitGeometry(g);
    const unsigned id = rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
    if (objects.size() <= id) objects.resize(id + 1);
    return id;
  }
};

GeometryScene::GeometryScene() : m(std::make_unique<Impl>()) {
  m->device = rtcNewDevice("verbose=0");
  if (!m->device) throw InternalError(fmt::format("cannot create an Embree device (error {})", int(rtcGetDeviceError(nullptr))));
  rtcSetDeviceErrorFunction(m->device, on_embree_error, &m->error);
  m->scene = rtcNewScene(m->device);
  rtcSetSceneFlags(m->scene, RTC_SCENE_FLAG_ROBUST);
}

GeometryScene::~GeometryScene() {
  if (m->scene) rtcReleaseScene(m->scene);
  if (m->device) rtcReleaseDevice(m->device);
}

void GeometryScene::add_sphere(const Vec3f& c, float r, int32_t material) {
  RTCGeometry g = rtcNewGeometry(m->device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float), 1));
  v[0] = c.x;
  v[1] = c.y;
  v[2] = c.z;
  v[3] = r;
  const unsigned id = m->attach(g);
  m->objects[id].material = material;
}

void GeometryScene::add_plane(const Vec3f& point, const Vec3f& normal, int32_t material) {
  m->planes.push_back(std::make_unique<Plane>(Plane{point, normalize(normal)}));
  RTCGeometry g = rtcNewGeometry(m->device, RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryUserPrimitiveCount(g, 1);
  rtcSetGeometryUserData(g, m->planes.back().get());
  rtcSetGeometryBoundsFunction(g, plane_bounds, nullptr);
  rtcSetGeometryIntersectFunction(g, plane_intersect);
  rtcSetGeometryOccludedFunction(g, plane_occluded);
  const unsigned id = m->attach(g);
  m->objects[id].material = material;
}

void GeometryScene::add_box(const Box3f& b, int32_t material) {
  TriangleMesh mesh;
  for (int i = 0; i < 8; ++i) mesh.positions.push_back({i & 1 ? b.hi.x : b.lo.x, i & 2 ? b.hi.y : b.lo.y, i & 4 ? b.hi.z : b.lo.z});
  // two counter-clockwise triangles per face, seen from outside
  mesh.indices = {0, 2, 1, 1, 2, 3,  4, 5, 6, 5, 7, 6,  0, 1, 4, 1, 5, 4,
                  2, 6, 3, 3, 6, 7,  0, 4, 2, 2, 4, 6,  1, 3, 5, 3, 7, 5};
  add_mesh(mesh, material);
}

void GeometryScene::add_mesh(const TriangleMesh& mesh, int32_t material) {
  WG_CHECK(mesh.indices.size() % 3 == 0);
  RTCGeometry g = rtcNewGeometry(m->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(
      rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.positions.size()));
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    v[3 * i] = mesh.positions[i].x;
    v[3 * i + 1] = mesh.positions[i].y;
    v[3 * i + 2] = mesh.positions[i].z;
  }
  auto* idx = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), mesh.indices.size() / 3));
  std::copy(mesh.indices.begin(), mesh.indices.end(), idx);
  const unsigned id = m->attach(g);
  m->objects[id].material = material;
  if (mesh.normals.size() == mesh.positions.size()) {
    m->objects[id].normals = mesh.normals;
    m->objects[id].indices = mesh.indices;
  }
}

void GeometryScene::commit() {
  rtcCommitScene(m->scene);
  if (!m->error.empty()) throw InternalError(m->error);
  m->committed = true;
}

size_t GeometryScene::object_count() const { return m->objects.size(); }

SurfaceHit GeometryScene::intersect(const Vec3f& o, const Vec3f& d, float tmin, float tmax) const {
  SurfaceHit out;
  if (m->objects.empty()) return out;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh{};
  rh.ray.org_x = o.x;
  rh.ray.org_y = o.y;
  rh.ray.org_z = o.z;
  rh.ray.dir_x = d.x;
  rh.ray.dir_y = d.y;
  rh.ray.dir_z = d.z;
  rh.ray.tnear = tmin;
  rh.ray.tfar = tmax;
  rh.ray.mask = 0xffffffffu;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(m->scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return out;
  const Impl::Object& obj = m->objects[rh.hit.geomID];
  out.t = rh.ray.tfar;
  out.material = obj.material;
  Vec3f n(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
  if (!obj.normals.empty()) {
    // smooth shading: barycentric blend of the vertex normals
    const uint32_t* tri = &obj.indices[3 * size_t(rh.hit.primID)];
    const float u = rh.hit.u, w = rh.hit.v;
    const Vec3f s = obj.normals[tri[0]] * (1 - u - w) + obj.normals[tri[1]] * u + obj.normals[tri[2]] * w;
    if (dot(s, s) > 0) n = dot(s, n) < 0 ? -s : s;
  }
  out.normal = normalize(n);
  return out;
}

bool GeometryScene::occluded(const Vec3f& o, const Vec3f& d, float tmin, float tmax) const {
  if (m->objects.empty()) return false;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay ray{};
  ray.org_x = o.x;
  ray.org_y = o.y;
  ray.org_z = o.z;
  ray.dir_x = d.x;
  ray.dir_y = d.y;
  ray.dir_z = d.z;
  ray.tnear = tmin;
  ray.tfar = tmax;
  ray.mask = 0xffffffffu;
  rtcOccluded1(m->scene, &ctx, &ray);
  return ray.tfar < 0.0f;
}

}  // namespace wg::geometry
