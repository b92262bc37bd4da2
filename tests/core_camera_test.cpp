// The world↔screen mapping of SPEC §3 against hand-computed rays, both forms.

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <utility>

#include "core/camera.h"
#include "core/error.h"

using namespace dvrx;

namespace {

void checkVec(glm::dvec3 a, glm::dvec3 b, double tol = 1e-12) {
    INFO("(" << a.x << ", " << a.y << ", " << a.z << ") vs (" << b.x << ", " << b.y << ", " << b.z
             << ")");
    CHECK(std::abs(a.x - b.x) <= tol);
    CHECK(std::abs(a.y - b.y) <= tol);
    CHECK(std::abs(a.z - b.z) <= tol);
}

/// The field name of the InputError thrown by fn ("" when none is thrown).
template <class Fn> std::string errorField(Fn&& fn) {
    try {
        fn();
    } catch (const InputError& e) {
        return e.field();
    }
    return "";
}

} // namespace

TEST_CASE("camera: exact sines and cosines at multiples of 90 degrees", "[core][camera]") {
    CHECK(sinDeg(0) == 0.0);
    CHECK(sinDeg(90) == 1.0);
    CHECK(sinDeg(180) == 0.0);
    CHECK(sinDeg(-90) == -1.0);
    CHECK(sinDeg(450) == 1.0);
    CHECK(cosDeg(90) == 0.0);
    CHECK(cosDeg(180) == -1.0);
    CHECK(cosDeg(-270) == 0.0);
    CHECK(sinDeg(30) == Approx(0.5).margin(1e-15));
    CHECK(cosDeg(60) == Approx(0.5).margin(1e-15));
}

TEST_CASE("camera: explicit orthographic rays", "[core][camera]") {
    // f = (0,0,−1), r = f × up = (1,0,0), u = r × f = (0,1,0); w = 4, h = w·H/W = 2.
    ExplicitView v;
    v.eye = {1, 2, 3};
    v.center = {1, 2, 0};
    v.up = {0, 1, 0};
    v.width = 4;
    const Camera c = Camera::fromExplicit(Projection::Orthographic, v, 4, 2);
    checkVec(c.forward(), {0, 0, -1});
    checkVec(c.right(), {1, 0, 0});
    checkVec(c.up(), {0, 1, 0});
    CHECK(c.viewHeight() == 2.0);
    // Pixel (0,0): px = (0.5/4 − 0.5)·4 = −1.5, py = (0.5 − 0.5/2)·2 = 0.5.
    Ray r = c.pixelRay(0, 0);
    checkVec(r.origin, {-0.5, 2.5, 3});
    checkVec(r.dir, {0, 0, -1});
    // Pixel (3,1): px = 1.5, py = −0.5.
    r = c.pixelRay(3, 1);
    checkVec(r.origin, {2.5, 1.5, 3});
    // A tilted up vector is made orthogonal: u = r × f.
    v.up = {0, 1, 1};
    const Camera t = Camera::fromExplicit(Projection::Orthographic, v, 4, 2);
    checkVec(t.up(), {0, 1, 0});
}

TEST_CASE("camera: explicit perspective rays", "[core][camera]") {
    // fov 90: tan(φ/2) = 1. W = 2, H = 1: aspect 2.
    ExplicitView v;
    v.eye = {0, 0, 0};
    v.center = {0, 0, -5};
    v.fovYDeg = 90;
    const Camera c = Camera::fromExplicit(Projection::Perspective, v, 2, 1);
    // Pixel (0,0): a = (2·0.5/2 − 1)·1·2 = −1, b = 0 → normalize(−1, 0, −1).
    Ray r = c.pixelRay(0, 0);
    checkVec(r.origin, {0, 0, 0});
    checkVec(r.dir, glm::dvec3(-1, 0, -1) / std::numbers::sqrt2);
    checkVec(c.pixelRay(1, 0).dir, glm::dvec3(1, 0, -1) / std::numbers::sqrt2);
    // W = H = 2: pixel (0,0) has a = −0.5, b = 0.5.
    const Camera s = Camera::fromExplicit(Projection::Perspective, v, 2, 2);
    checkVec(s.pixelRay(0, 0).dir, glm::normalize(glm::dvec3(-0.5, 0.5, -1)));
    checkVec(s.pixelRay(1, 1).dir, glm::normalize(glm::dvec3(0.5, -0.5, -1)));
    // Every direction is unit length.
    const Camera big = Camera::fromExplicit(Projection::Perspective, v, 7, 5);
    for (int y = 0; y < 5; ++y)
        for (int x = 0; x < 7; ++x)
            CHECK(glm::length(big.pixelRay(x, y).dir) == Approx(1.0).margin(1e-15));
}

TEST_CASE("camera: orbit form", "[core][camera]") {
    // Box [0,2]³: centre (1,1,1), R = √3.
    const glm::dvec3 lo(0.0), hi(2.0), c(1.0);
    const double R = std::sqrt(3.0);

    SECTION("azimuth 0, elevation 0: eye on +z looking −z, +y up") {
        const Camera cam = Camera::fromOrbit(Projection::Orthographic, {0, 0, 0, 1}, lo, hi, 8, 8);
        checkVec(cam.eye(), c + glm::dvec3(0, 0, 2 * R)); // D = 2R
        CHECK(cam.forward() == glm::dvec3(0, 0, -1));     // exact: axis-parallel
        CHECK(cam.up() == glm::dvec3(0, 1, 0));
        CHECK(cam.right() == glm::dvec3(1, 0, 0));
        CHECK(cam.viewWidth() == Approx(2 * R).margin(1e-15));
        // The central rays: pixel (4,4) sits one half pixel right and below the centre.
        const Ray r = cam.pixelRay(4, 4);
        const double half = 2 * R / 8 / 2;
        checkVec(r.origin, c + glm::dvec3(half, -half, 2 * R));
    }

    SECTION("azimuth 90: eye on +x looking −x") {
        const Camera cam = Camera::fromOrbit(Projection::Orthographic, {90, 0, 0, 1}, lo, hi, 8, 8);
        checkVec(cam.eye(), c + glm::dvec3(2 * R, 0, 0));
        CHECK(cam.forward() == glm::dvec3(-1, 0, 0));
        CHECK(cam.up() == glm::dvec3(0, 1, 0));
        CHECK(cam.right() == glm::dvec3(0, 0, -1)); // f × up
    }

    SECTION("elevation 90: looking down −y, up = (−sin el·sin az, cos el, −sin el·cos az)") {
        Camera cam = Camera::fromOrbit(Projection::Orthographic, {0, 90, 0, 1}, lo, hi, 8, 8);
        checkVec(cam.eye(), c + glm::dvec3(0, 2 * R, 0));
        CHECK(cam.forward() == glm::dvec3(0, -1, 0));
        CHECK(cam.up() == glm::dvec3(0, 0, -1));
        CHECK(cam.right() == glm::dvec3(1, 0, 0));
        cam = Camera::fromOrbit(Projection::Orthographic, {90, 90, 0, 1}, lo, hi, 8, 8);
        CHECK(cam.up() == glm::dvec3(-1, 0, 0));
        CHECK(cam.right() == glm::dvec3(0, 0, -1));
        // An oblique case against the formula directly.
        cam = Camera::fromOrbit(Projection::Orthographic, {30, 40, 0, 1}, lo, hi, 8, 8);
        const double sa = 0.5, ca = std::sqrt(3.0) / 2;
        const double se = std::sin(40 * std::numbers::pi / 180),
                     ce = std::cos(40 * std::numbers::pi / 180);
        checkVec(cam.eye(), c + 2 * R * glm::dvec3(ce * sa, se, ce * ca));
        checkVec(cam.up(), {-se * sa, ce, -se * ca});
        checkVec(cam.forward(), -glm::dvec3(ce * sa, se, ce * ca));
    }

    SECTION("roll 90 at azimuth 0, elevation 0 turns up to +x") {
        const Camera cam = Camera::fromOrbit(Projection::Orthographic, {0, 0, 90, 1}, lo, hi, 8, 8);
        checkVec(cam.up(), {1, 0, 0});
        checkVec(cam.right(), {0, -1, 0});
        checkVec(cam.forward(), {0, 0, -1});
    }

    SECTION("zoom and perspective distance") {
        Camera cam = Camera::fromOrbit(Projection::Orthographic, {0, 0, 0, 2}, lo, hi, 8, 4);
        CHECK(cam.viewWidth() == Approx(R).margin(1e-15)); // w = 2R/zoom
        CHECK(cam.viewHeight() == Approx(R / 2).margin(1e-15));
        checkVec(cam.eye(), c + glm::dvec3(0, 0, 2 * R)); // D = 2R whatever the zoom
        cam = Camera::fromOrbit(Projection::Perspective, {0, 0, 0, 1}, lo, hi, 8, 8);
        const double D = R / std::sin(15 * std::numbers::pi / 180);
        CHECK(cam.fovYDeg() == 30.0);
        checkVec(cam.eye(), c + glm::dvec3(0, 0, D));
        cam = Camera::fromOrbit(Projection::Perspective, {0, 0, 0, 2}, lo, hi, 8, 8);
        checkVec(cam.eye(), c + glm::dvec3(0, 0, D / 2));
        // Pixel (4,0): a = (2·4.5/8 − 1)·tan 15°, b = (1 − 2·0.5/8)·tan 15° (W = H).
        const Ray r = cam.pixelRay(4, 0);
        const double t15 = std::tan(15 * std::numbers::pi / 180);
        checkVec(r.dir, glm::normalize(glm::dvec3(0.125 * t15, 0.875 * t15, -1)));
        checkVec(r.origin, cam.eye());
    }
}

TEST_CASE("camera: degenerate input throws InputError naming the field", "[core][camera]") {
    ExplicitView v;
    v.eye = {0, 0, 5};
    v.center = {0, 0, 0};
    v.up = {0, 0, 1}; // parallel to the view direction
    CHECK(errorField([&] { Camera::fromExplicit(Projection::Orthographic, v, 4, 4); }) ==
          "camera.up");
    v.up = {0, 0, 0};
    CHECK(errorField([&] { Camera::fromExplicit(Projection::Perspective, v, 4, 4); }) ==
          "camera.up");
    v.up = {0, 1, 0};
    v.center = v.eye;
    CHECK(errorField([&] { Camera::fromExplicit(Projection::Orthographic, v, 4, 4); }) ==
          "camera.center");
    v.center = {0, 0, 0};
    CHECK(errorField([&] { Camera::fromExplicit(Projection::Orthographic, v, 0, 4); }) ==
          "image.width");
    CHECK(errorField([&] { Camera::fromExplicit(Projection::Orthographic, v, 4, 0); }) ==
          "image.height");
    v.width = 0;
    CHECK(errorField([&] { Camera::fromExplicit(Projection::Orthographic, v, 4, 4); }) ==
          "camera.width");
    v.fovYDeg = 180;
    CHECK(errorField([&] { Camera::fromExplicit(Projection::Perspective, v, 4, 4); }) ==
          "camera.fov_y");
    CHECK(errorField([&] {
              Camera::fromOrbit(Projection::Orthographic, {0, 0, 0, 0}, glm::dvec3(0),
                                glm::dvec3(1), 4, 4);
          }) == "camera.zoom");
}

TEST_CASE("camera: screenPosition inverts rayAt", "[core][camera]") {
    // For both projections: the ray through screenPosition(p) passes through p, and points on
    // a pixel's ray map back to that pixel's centre.
    const glm::dvec3 lower(-3, 1, 2), upper(5, 4, 9);
    for (Projection proj : {Projection::Orthographic, Projection::Perspective}) {
        const Camera cam = Camera::fromOrbit(proj, {35, -20, 10, 1.3}, lower, upper, 64, 48);
        for (int i = 0; i < 50; ++i) {
            const glm::dvec3 p = lower + (upper - lower) * glm::dvec3(std::fmod(i * 0.37, 1.0),
                                                                      std::fmod(i * 0.61, 1.0),
                                                                      std::fmod(i * 0.83, 1.0));
            double sx = 0, sy = 0;
            REQUIRE(cam.screenPosition(p, sx, sy));
            const Ray r = cam.rayAt(sx, sy);
            const glm::dvec3 q = p - r.origin;
            const double along = glm::dot(q, r.dir);
            CHECK(glm::length(q - along * r.dir) <= 1e-9 * glm::length(upper - lower));
        }
        const Ray r = cam.pixelRay(17, 30);
        double sx = 0, sy = 0;
        REQUIRE(cam.screenPosition(r.origin + 7.5 * r.dir, sx, sy));
        CHECK(sx == Approx(17.5).margin(1e-9));
        CHECK(sy == Approx(30.5).margin(1e-9));
    }
    // Behind a perspective eye there is no screen position.
    const Camera persp =
        Camera::fromOrbit(Projection::Perspective, {0, 0, 0, 1}, lower, upper, 64, 48);
    double sx = 0, sy = 0;
    CHECK_FALSE(persp.screenPosition(persp.eye() - persp.forward(), sx, sy));
}

TEST_CASE("camera: a pixel offset moves every ray and screen position by that many pixels",
          "[core][camera]") {
    const glm::dvec3 lower(-3, 1, 2), upper(5, 4, 9);
    for (Projection proj : {Projection::Orthographic, Projection::Perspective}) {
        const Camera cam = Camera::fromOrbit(proj, {35, -20, 10, 1.3}, lower, upper, 64, 48);
        const Camera same = cam.withPixelOffset(0.0, 0.0);
        const Camera moved = cam.withPixelOffset(0.25, -0.5);
        for (auto [x, y] : {std::pair{0, 0}, std::pair{63, 47}, std::pair{17, 30}}) {
            // Offset 0 is the camera itself, bit for bit.
            CHECK(same.pixelRay(x, y).origin == cam.pixelRay(x, y).origin);
            CHECK(same.pixelRay(x, y).dir == cam.pixelRay(x, y).dir);
            // Offset (dx, dy): the ray of the unmoved camera at (x + 0.5 + dx, y + 0.5 + dy).
            const Ray a = moved.pixelRay(x, y), b = cam.rayAt(x + 0.75, y + 0.0);
            checkVec(a.origin, b.origin);
            checkVec(a.dir, b.dir);
            // screenPosition is in the moved camera's pixels: that ray's points map to the centre.
            double sx = 0, sy = 0;
            REQUIRE(moved.screenPosition(a.origin + 3.0 * a.dir, sx, sy));
            CHECK(sx == Approx(x + 0.5).margin(1e-9));
            CHECK(sy == Approx(y + 0.5).margin(1e-9));
        }
        // Offsets add up.
        const Ray twice = moved.withPixelOffset(0.25, -0.5).pixelRay(5, 6);
        const Ray once = cam.withPixelOffset(0.5, -1.0).pixelRay(5, 6);
        checkVec(twice.origin, once.origin);
        checkVec(twice.dir, once.dir);
        CHECK(moved.pixelOffset() == glm::dvec2(0.25, -0.5));
    }
}
