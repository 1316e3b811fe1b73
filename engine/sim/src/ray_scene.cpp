#include "hmr/sim/ray_scene.h"

#include <embree3/rtcore.h>
#include <fmt/format.h>

#include <cmath>
#include <mutex>

#include "hmr/core/error.h"

namespace hmr {
namespace {

// One Embree device for the process: a handle to Embree's thread pool, created on first use and
// never changed afterwards.
RTCDevice device() {
  static RTCDevice d = [] {
    RTCDevice dev = rtcNewDevice(nullptr);
    if (dev == nullptr) throw IoError("cannot create the Embree ray-tracing device");
    return dev;
  }();
  return d;
}

}  // namespace

struct RayScene::Impl {
  struct Object {
    RTCScene scene = nullptr;
    RTCGeometry mesh = nullptr;
    RTCGeometry instance = nullptr;
    unsigned top_id = 0;
    Eigen::Index vertices = 0;
    bool dirty = false;
  };
  RTCScene top = nullptr;
  std::vector<Object> objects;
  std::vector<int> object_of_top_id;
  bool top_dirty = true;

  Impl() {
    top = rtcNewScene(device());
    rtcSetSceneFlags(top, RTC_SCENE_FLAG_DYNAMIC);
    rtcSetSceneBuildQuality(top, RTC_BUILD_QUALITY_LOW);
  }
  ~Impl() {
    for (Object& o : objects) {
      rtcReleaseGeometry(o.instance);
      rtcReleaseGeometry(o.mesh);
      rtcReleaseScene(o.scene);
    }
    rtcReleaseScene(top);
  }
};

RayScene::RayScene() : impl_(std::make_unique<Impl>()) {}
RayScene::~RayScene() = default;

int RayScene::add(const Points3& vertices, const Faces3& faces, bool dynamic) {
  if (vertices.rows() == 0 || faces.rows() == 0) throw InputError("RayScene::add: empty mesh");
  if (faces.minCoeff() < 0 || faces.maxCoeff() >= vertices.rows())
    throw InputError("RayScene::add: face index out of range");
  Impl::Object o;
  o.vertices = vertices.rows();
  o.scene = rtcNewScene(device());
  rtcSetSceneBuildQuality(o.scene, dynamic ? RTC_BUILD_QUALITY_LOW : RTC_BUILD_QUALITY_HIGH);
  if (dynamic) rtcSetSceneFlags(o.scene, RTC_SCENE_FLAG_DYNAMIC);
  o.mesh = rtcNewGeometry(device(), RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetGeometryBuildQuality(o.mesh, dynamic ? RTC_BUILD_QUALITY_REFIT : RTC_BUILD_QUALITY_HIGH);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(o.mesh, RTC_BUFFER_TYPE_VERTEX, 0,
                                                        RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                        static_cast<std::size_t>(vertices.rows())));
  for (Eigen::Index i = 0; i < vertices.rows(); ++i) {
    for (int k = 0; k < 3; ++k) v[3 * i + k] = static_cast<float>(vertices(i, k));
  }
  auto* f = static_cast<unsigned*>(rtcSetNewGeometryBuffer(o.mesh, RTC_BUFFER_TYPE_INDEX, 0,
                                                           RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                                           static_cast<std::size_t>(faces.rows())));
  for (Eigen::Index i = 0; i < faces.rows(); ++i) {
    for (int k = 0; k < 3; ++k) f[3 * i + k] = static_cast<unsigned>(faces(i, k));
  }
  rtcCommitGeometry(o.mesh);
  rtcAttachGeometry(o.scene, o.mesh);
  rtcCommitScene(o.scene);
  o.instance = rtcNewGeometry(device(), RTC_GEOMETRY_TYPE_INSTANCE);
  rtcSetGeometryInstancedScene(o.instance, o.scene);
  const float identity[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
  rtcSetGeometryTransform(o.instance, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, identity);
  rtcCommitGeometry(o.instance);
  o.top_id = rtcAttachGeometry(impl_->top, o.instance);
  if (impl_->object_of_top_id.size() <= o.top_id) impl_->object_of_top_id.resize(o.top_id + 1, -1);
  impl_->object_of_top_id[o.top_id] = static_cast<int>(impl_->objects.size());
  impl_->objects.push_back(o);
  impl_->top_dirty = true;
  return static_cast<int>(impl_->objects.size()) - 1;
}

void RayScene::update(int object, const Points3& vertices) {
  check(object >= 0 && object < numObjects(), "RayScene::update: unknown object");
  Impl::Object& o = impl_->objects[static_cast<std::size_t>(object)];
  if (vertices.rows() != o.vertices) {
    throw InputError(fmt::format("RayScene::update: {} vertices for an object of {}",
                                 vertices.rows(), o.vertices));
  }
  auto* v = static_cast<float*>(rtcGetGeometryBufferData(o.mesh, RTC_BUFFER_TYPE_VERTEX, 0));
  for (Eigen::Index i = 0; i < vertices.rows(); ++i) {
    for (int k = 0; k < 3; ++k) v[3 * i + k] = static_cast<float>(vertices(i, k));
  }
  rtcUpdateGeometryBuffer(o.mesh, RTC_BUFFER_TYPE_VERTEX, 0);
  o.dirty = true;
}

void RayScene::setEnabled(int object, bool enabled) {
  check(object >= 0 && object < numObjects(), "RayScene::setEnabled: unknown object");
  Impl::Object& o = impl_->objects[static_cast<std::size_t>(object)];
  if (enabled) {
    rtcEnableGeometry(o.instance);
  } else {
    rtcDisableGeometry(o.instance);
  }
  impl_->top_dirty = true;
}

void RayScene::commit() {
  for (Impl::Object& o : impl_->objects) {
    if (!o.dirty) continue;
    rtcCommitGeometry(o.mesh);
    rtcCommitScene(o.scene);
    rtcCommitGeometry(o.instance);
    o.dirty = false;
    impl_->top_dirty = true;
  }
  if (impl_->top_dirty) rtcCommitScene(impl_->top);
  impl_->top_dirty = false;
}

RayHit RayScene::cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float t_near,
                      float t_far) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray.org_x = origin.x();
  rh.ray.org_y = origin.y();
  rh.ray.org_z = origin.z();
  rh.ray.dir_x = direction.x();
  rh.ray.dir_y = direction.y();
  rh.ray.dir_z = direction.z();
  rh.ray.tnear = t_near;
  rh.ray.tfar = t_far;
  rh.ray.time = 0;
  rh.ray.mask = 0xffffffffu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->top, &context, &rh);
  RayHit out;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return out;
  out.hit = true;
  out.distance = rh.ray.tfar;
  const Eigen::Vector3f n(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
  const float norm = n.norm();
  out.cos_incidence = norm > 0 ? std::abs(n.dot(direction)) / (norm * direction.norm()) : 0.0f;
  const unsigned inst = rh.hit.instID[0];
  out.object = inst < impl_->object_of_top_id.size() ? impl_->object_of_top_id[inst] : -1;
  return out;
}

int RayScene::numObjects() const {
  return static_cast<int>(impl_->objects.size());
}

}  // namespace hmr
