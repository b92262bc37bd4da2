#include "raycast/embree_support.h"

#include <cstdio>

#include "core/error.h"

namespace dvrx::raycast {
namespace {

void embreeError(void*, RTCError code, const char* message) {
    std::fprintf(stderr, "dvrx: Embree error %d: %s\n", int(code), message ? message : "");
}

} // namespace

RTCDevice newEmbreeDevice() {
    RTCDevice device = rtcNewDevice(nullptr);
    DVRX_CHECK(device != nullptr);
    rtcSetDeviceErrorFunction(device, embreeError, nullptr);
    return device;
}

RTCRayHit embreeRayHit(glm::dvec3 o, glm::dvec3 d, float tNear, float tFar) {
    RTCRayHit rh;
    rh.ray.org_x = float(o.x);
    rh.ray.org_y = float(o.y);
    rh.ray.org_z = float(o.z);
    rh.ray.dir_x = float(d.x);
    rh.ray.dir_y = float(d.y);
    rh.ray.dir_z = float(d.z);
    rh.ray.tnear = tNear;
    rh.ray.tfar = tFar;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.flags = 0;
    rh.ray.time = 0.0f;
    rh.ray.id = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    return rh;
}

} // namespace dvrx::raycast
