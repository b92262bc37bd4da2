// dvrx_segment_bench: nanoseconds per segment integral (core/segment_models.h) on the segments
// a real render integrates — ray-face-data on the blobs 64³ field at 512², oblique view — so
// that a change to the series or the piece handling can be timed without the walk around it.
//
//   build/bench/dvrx_segment_bench     (one thread; best of 9 passes over the same inputs)
//
// Reports: every segment, the segments with σ > 0 somewhere, how many of those span more
// than one TF piece, and integrateLinearPiece alone on those segments' end samples.

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <vector>

#include "bench/bench_support.h"
#include "core/allocator.h"
#include "core/segment_models.h"
#include "raycast/ray_caster.h"

using namespace dvrx;
using namespace dvrx::bench;
using namespace dvrx::raycast;

namespace {

struct Input {
    double length, sIn, sOut;
};

template <class Fn> double bestNsPer(size_t count, Fn&& pass) {
    double best = 1e30;
    for (int r = 0; r < 9; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        pass();
        best = std::min(
            best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    return best * 1e9 / double(count);
}

} // namespace

int main() {
    configureAllocator();
    const Scene scene = blobsScene();
    const Camera camera = obliqueCamera(scene.grid, 512);
    RenderOptions opt;
    opt.threads = 1; // the visitor below is not thread-safe
    opt.metrics = MetricSet::none();
    std::vector<Input> all;
    opt.segmentVisitor = [&](const SegmentRecord& r) {
        all.push_back({r.segment.tOut - r.segment.tIn, r.segment.sIn, r.segment.sOut});
    };
    renderRayCaster(scene.volume(), camera, opt, SegmentModel::FaceData);
    const TransferFunction& tf = scene.tf;
    std::vector<Input> visible;
    size_t multi = 0;
    for (const Input& s : all) {
        const double a = std::min(s.sIn, s.sOut), b = std::max(s.sIn, s.sOut);
        if (tf.clearOver(a, b))
            continue;
        visible.push_back(s);
        const int first = tf.pieceIndex(a);
        if (first + 1 < int(tf.points().size()) && tf.points()[size_t(first) + 1].v < b)
            ++multi;
    }
    double sink = 0;
    auto integrate = [&](const std::vector<Input>& v) {
        return bestNsPer(v.size(), [&] {
            for (const Input& s : v) {
                const SegmentColor c = integrateDataSegment(tf, s.length, s.sIn, s.sOut);
                sink += c.alpha + c.color.x;
            }
        });
    };
    std::printf("integrateDataSegment, blobs 64^3 ray-face-data segments (512^2, az 30 el 20):\n");
    std::printf("  all %zu segments: %.1f ns each\n", all.size(), integrate(all));
    std::printf("  %zu with sigma > 0 (%zu span two or more TF pieces): %.1f ns each\n",
                visible.size(), multi, integrate(visible));
    // The same segments in batches of DataSegmentBatch::kCapacity (as the ray caster's image
    // renders integrate them); every result must equal the one-at-a-time one bit for bit.
    // forEachBatch(v, fn): fn(batch, first, n) after each batch's finish().
    auto forEachBatch = [&](const std::vector<Input>& v, auto&& fn) {
        DataSegmentBatch batch(tf);
        std::array<size_t, DataSegmentBatch::kCapacity> index{};
        auto flush = [&] {
            batch.finish();
            fn(batch, index);
            batch.clear();
        };
        for (size_t i = 0; i < v.size(); ++i) {
            if (batch.add(v[i].length, v[i].sIn, v[i].sOut))
                index[size_t(batch.size() - 1)] = i;
            if (batch.full())
                flush();
        }
        if (batch.size() > 0)
            flush();
    };
    const double nsBatched = bestNsPer(visible.size(), [&] {
        forEachBatch(visible, [&](const DataSegmentBatch& batch, const auto&) {
            for (int k = 0; k < batch.size(); ++k)
                sink += batch[k].alpha + batch[k].color.x;
        });
    });
    size_t mismatches = 0;
    forEachBatch(visible, [&](const DataSegmentBatch& batch, const auto& index) {
        for (int k = 0; k < batch.size(); ++k) {
            const Input& s = visible[index[size_t(k)]];
            const SegmentColor one = integrateDataSegment(tf, s.length, s.sIn, s.sOut);
            const SegmentColor& b = batch[k];
            mismatches += (one.alpha != b.alpha || one.color != b.color || one.tau != b.tau);
        }
    });
    std::printf("  the same %zu in batches of %d: %.1f ns each (%zu differ from one at a time)\n",
                visible.size(), DataSegmentBatch::kCapacity, nsBatched, mismatches);
    struct Piece {
        double length;
        glm::dvec3 c0;
        double s0;
        glm::dvec3 c1;
        double s1;
    };
    std::vector<Piece> pieces;
    for (const Input& s : visible) {
        const TfSample a = tf(s.sIn), b = tf(s.sOut);
        pieces.push_back({s.length, {a.r, a.g, a.b}, a.sigma, {b.r, b.g, b.b}, b.sigma});
    }
    const double nsPiece = bestNsPer(pieces.size(), [&] {
        for (const Piece& p : pieces)
            sink += integrateLinearPiece(p.length, p.c0, p.s0, p.c1, p.s1).alpha;
    });
    std::printf("  integrateLinearPiece alone on their end samples: %.1f ns each\n", nsPiece);
    return sink == 0.125 ? 1 : 0; // keeps the work observable
}
