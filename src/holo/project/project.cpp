#include "holo/project/project.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "holo/project/assign_math.h"
#include "holo/util/error.h"
#include "holo/util/random.h"

namespace holo {

ProjectConstants ProjectConstantsOf(const RunOptions& options, int frame) {
    const SlmSpec& slm = options.slm;
    ProjectConstants c;
    c.frame = uint64_t(frame);
    c.frameKey = RandomFrameKey(options.render.seed, uint64_t(frame));
    c.randomPhase = options.render.pointPhase == PointPhase::Random;
    c.evenSplit = options.render.channelSelect == ChannelSelect::Even;
    c.halfWidth = 0.5 * slm.width * slm.pitch;
    c.halfHeight = 0.5 * slm.height * slm.pitch;
    c.dNear = options.scene.dNear, c.dFar = options.scene.dFar;
    c.dMin = options.hologram.dMin, c.dMax = options.hologram.dMax;
    c.radiusScale = options.hologram.radiusScale;
    for (int k = 0; k < kChannels; ++k) c.tanThetaMax[k] = slm.TanThetaMax(k);
    return c;
}

void AssignAndProject(FramePoints& frame, const RunOptions& options) {
    const ScenePoints& scene = frame.scene;
    HOLO_CHECK_MSG(scene.shaded || scene.empty(), "points must be shaded before assignment");
    const std::size_t n = scene.size();
    HologramPoints& out = frame.hologram;
    out.resize(n);
    frame.diskRadius.resize(n);
    const ProjectConstants c = ProjectConstantsOf(options, frame.frame);
    const Camera& camera = frame.camera;

    // The per-point formulas are assign_math.h's, which gpu/shaders/project.comp runs too.
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, n, 8192), [&](const tbb::blocked_range<std::size_t>& range) {
            for (std::size_t i = range.begin(); i < range.end(); ++i) {
                const float c0 = scene.radiance[0][i], c1 = scene.radiance[1][i], c2 = scene.radiance[2][i];
                const uint8_t channel = AssignedChannel(c.evenSplit, c0, c1, c2, i, c.frame, c.frameKey);
                // Paper 3.3: perspective from the projection centre with the original depth.
                const Vec3 p{scene.position[0][i], scene.position[1][i], scene.position[2][i]};
                const ViewProjection view = Project(camera, p);
                const double depth = RemapDepth(view.depth, c.dNear, c.dFar, c.dMin, c.dMax);
                out.x[i] = view.ndcX * c.halfWidth;
                out.y[i] = view.ndcY * c.halfHeight;
                out.depth[i] = depth;
                out.amplitude[i] = AssignedAmplitude(c.evenSplit, channel, c0, c1, c2, scene.weight[i]);
                out.phase[i] = AssignedPhase(c.randomPhase, i, c.frameKey);
                out.channel[i] = channel;
                frame.diskRadius[i] = DiskRadius(c.radiusScale, depth, c.tanThetaMax[channel]);
            }
        });
}

}  // namespace holo
