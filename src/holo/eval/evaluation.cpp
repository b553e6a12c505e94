#include "holo/eval/evaluation.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>

#include "holo/eval/defocus_reference.h"
#include "holo/eval/reference.h"
#include "holo/eval/series.h"
#include "holo/io/file.h"
#include "holo/io/image.h"
#include "holo/io/png.h"
#include "holo/metrics/flip.h"
#include "holo/metrics/quality.h"
#include "holo/project/pipeline.h"
#include "holo/splat/tile.h"
#include "holo/util/timing.h"

namespace holo {

namespace fs = std::filesystem;

namespace {

// ---- The paper's optical figures (section 4), for the tables' side-by-side columns ----

struct PaperQuality {
    double psnr, ssim, lpips;
};
const std::map<std::pair<int, int64_t>, PaperQuality>& PaperTable1() {
    static const std::map<std::pair<int, int64_t>, PaperQuality> table{
        {{1, 10000}, {13.855, 0.403, 0.725}},    {{1, 100000}, {14.583, 0.375, 0.734}},
        {{1, 500000}, {14.750, 0.374, 0.731}},   {{1, 1000000}, {14.773, 0.374, 0.727}},
        {{1, 4000000}, {14.795, 0.375, 0.729}},  {{3, 10000}, {14.234, 0.449, 0.695}},
        {{3, 100000}, {14.791, 0.433, 0.684}},   {{3, 500000}, {15.024, 0.442, 0.670}},
        {{3, 1000000}, {15.033, 0.443, 0.669}},  {{3, 4000000}, {15.043, 0.443, 0.672}},
        {{8, 10000}, {14.998, 0.520, 0.626}},    {{8, 100000}, {15.274, 0.562, 0.570}},
        {{8, 500000}, {15.321, 0.575, 0.547}},   {{8, 1000000}, {15.331, 0.577, 0.541}},
        {{8, 4000000}, {15.331, 0.578, 0.538}},  {{20, 10000}, {15.406, 0.584, 0.558}},
        {{20, 100000}, {15.470, 0.650, 0.469}},  {{20, 500000}, {15.481, 0.664, 0.448}},
        {{20, 1000000}, {15.493, 0.665, 0.444}}, {{20, 4000000}, {15.480, 0.667, 0.443}},
        {{100, 4000000}, {15.491, 0.732, 0.367}}};
    return table;
}
// Table 3 (n_h = 100, n_p = 4e6): r -> quality and seconds for the 100 holograms.
std::optional<std::pair<PaperQuality, double>> PaperTable3(double r) {
    static const std::vector<std::pair<double, std::pair<PaperQuality, double>>> rows{
        {1.0, {{15.491, 0.732, 0.367}, 3.247}},
        {0.5, {{15.500, 0.741, 0.321}, 1.513}},
        {0.25, {{15.778, 0.738, 0.330}, 1.322}},
        {0.125, {{15.522, 0.725, 0.380}, 1.324}},
        {0.0625, {{15.097, 0.709, 0.449}, 1.330}}};
    for (auto& [radius, value] : rows)
        if (std::abs(radius - r) < 1e-9) return value;
    return std::nullopt;
}
// Table 4 (n_p = 4e6, n_h = 8): viewports K (0: ours, raycast).
std::optional<PaperQuality> PaperTable4(int k) {
    static const std::map<int, PaperQuality> rows{{2, {13.353, 0.630, 0.568}},
                                                  {3, {13.463, 0.628, 0.573}},
                                                  {4, {13.417, 0.629, 0.576}},
                                                  {5, {13.511, 0.627, 0.581}},
                                                  {0, {14.132, 0.627, 0.529}}};
    auto it = rows.find(k);
    return it == rows.end() ? std::nullopt : std::optional<PaperQuality>(it->second);
}

// ---- Images ----

RgbPlanes Scaled(const RgbPlanes& image, double scale) {
    RgbPlanes out = image;
    for (RealPlane& p : out.channel)
        for (float& v : p.data) v = float(v * scale);
    return out;
}

double Luminance(const RgbPlanes& image, std::size_t p) {
    return 0.2126 * image.channel[0].data[p] + 0.7152 * image.channel[1].data[p] +
           0.0722 * image.channel[2].data[p];
}

// PSNR (sRGB) and mean FLIP over the masked pixels of an image already scaled onto `reference`.
std::pair<double, double> RegionScores(const RgbPlanes& scaled, const RgbPlanes& reference,
                                       const std::vector<uint8_t>& mask, double ppd) {
    double squared = 0.0;
    int64_t count = 0;
    for (std::size_t p = 0; p < mask.size(); ++p) {
        if (!mask[p]) continue;
        ++count;
        for (int c = 0; c < kChannels; ++c) {
            double d = SrgbEncode(scaled.channel[c].data[p]) - SrgbEncode(reference.channel[c].data[p]);
            squared += d * d;
        }
    }
    double psnr = count ? 10.0 * std::log10(1.0 / std::max(1e-12, squared / (3.0 * double(count)))) : NAN;
    RealPlane flip = FlipErrorMap(scaled.channel, reference.channel, {ppd});
    return {psnr, MaskedMean(flip, mask)};
}

std::string PaperPoints(int64_t n) {
    if (n >= 1000000 && n % 1000000 == 0) return fmt::format("{}e6", n / 1000000);
    if (n >= 100000 && n % 100000 == 0) return fmt::format("{}e5", n / 100000);
    if (n >= 10000 && n % 10000 == 0) return fmt::format("{}e4", n / 10000);
    return std::to_string(n);
}

std::string RadiusLabel(double r) {
    if (r == 1.0) return "r";
    double inverse = 1.0 / r;
    if (std::abs(inverse - std::round(inverse)) < 1e-9) return fmt::format("r/{}", int(std::round(inverse)));
    return fmt::format("{}r", r);
}

// The columns of the scores against the defocus-aware reference (defocus_reference.h), beside
// those against the pinhole: the same names with "_defocus".
std::vector<TableColumn> DefocusColumns(bool linear) {
    std::vector<TableColumn> c{{"psnr_srgb_defocus", "PSNR sRGB dof", 2},
                               {"ssim_srgb_defocus", "SSIM sRGB dof", 3},
                               {"flip_defocus", "FLIP dof", 3}};
    if (linear) {
        c.push_back({"psnr_linear_defocus", "PSNR lin dof", 2});
        c.push_back({"ssim_linear_defocus", "SSIM lin dof", 3});
    }
    return c;
}
std::vector<TableCell> DefocusCells(const ImageScore& s, bool linear) {
    std::vector<TableCell> c{s.psnrSrgb, s.ssimSrgb, s.flip};
    if (linear) c.insert(c.end(), {s.psnrLinear, s.ssimLinear});
    return c;
}
// Columns `before`, the defocus columns, then `after`.
std::vector<TableColumn> WithDefocus(std::vector<TableColumn> before, bool linear,
                                     const std::vector<TableColumn>& after) {
    for (TableColumn& c : DefocusColumns(linear)) before.push_back(c);
    before.insert(before.end(), after.begin(), after.end());
    return before;
}
std::vector<TableCell> Cells(std::vector<TableCell> before, const std::vector<TableCell>& middle,
                             const std::vector<TableCell>& after) {
    before.insert(before.end(), middle.begin(), middle.end());
    before.insert(before.end(), after.begin(), after.end());
    return before;
}

const char kDefocusCaption[] =
    " 'dof' columns (JSON keys *_defocus): the same scores against the defocus-aware reference, the "
    "view of an eye focused where the reconstruction is, through its pupil (docs/evaluation.md).";

struct Context {
    const EvalOptions& eval;
    RunOptions options;  // the miniature
    std::string outDir;
    const std::function<void(const std::string&)>& log;
    PinholeReference reference;
    double focusDepth = 0.0;             // d' the tables focus on
    double focusZ = 0.0;                 // the same as a distance from the SLM
    std::optional<RgbPlanes> converged{};  // scaled to the pinhole reference
    std::map<std::string, RgbPlanes> defocusReferences{};  // by view: see Defocus()
    Json figures = Json::MakeArray();
    Json series = Json::MakeArray();  // every series: its setup and timings

    std::optional<Pupil> ViewerPupil() const {
        return eval.viewerPupil < 1.0 ? std::optional<Pupil>(Pupil{0.0, 0.0, eval.viewerPupil})
                                      : std::nullopt;
    }
    EvalView MainView() const { return {focusZ, ViewerPupil()}; }

    // The defocus-aware reference of `ref` (rendered with `o`'s SLM, depth range from `o`) focused
    // at d' = focusDepth through `pupil`, for disks of radius scale r; computed once per view
    // (a view is known by its scene file, depth ranges, focus, pupil and r).
    const RgbPlanes& Defocus(const PinholeReference& ref, const RunOptions& o, double depth,
                             const std::optional<Pupil>& pupil, double r) {
        // Where the pupil lies inside every channel's cone of the disks (r tan(theta_k), Eq. 5), r
        // does not change the view: Table 3's and Figure 7's r = 1, 1/2, 1/4 share one reference
        // with the viewer pupil 0.25.
        bool coneClips = !pupil;
        for (int c = 0; c < kChannels && !coneClips; ++c) {
            const double coneTan = r * o.slm.TanThetaMax(c);
            coneClips = (std::hypot(pupil->cx, pupil->cy) + pupil->radius) * o.slm.SinThetaMax(c) >
                        coneTan / std::sqrt(1.0 + coneTan * coneTan);
        }
        const std::string key = fmt::format(
            "{} {} {} {} {} {} {} {} {} {} {}", o.scene.file, o.scene.dNear, o.scene.dFar, o.hologram.dMin,
            o.hologram.dMax, depth, pupil.has_value(), pupil ? pupil->cx : 0.0, pupil ? pupil->cy : 0.0,
            pupil ? pupil->radius : 0.0, coneClips ? fmt::format("{}", r) : std::string("pupil"));
        auto it = defocusReferences.find(key);
        if (it != defocusReferences.end()) return it->second;
        auto start = std::chrono::steady_clock::now();
        DefocusImage d = RenderDefocusReference(ref, o, {depth, pupil ? &*pupil : nullptr, r});
        double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        log(fmt::format(
            "defocus reference: focus d' = {:.3f} mm, pupil {}, r = {}: blur up to {:.1f} / {:.1f} "
            "/ {:.1f} px (r, g, b), {} / {} / {} directions, {:.2f} s",
            depth * 1e3,
            pupil ? fmt::format("({}, {}) radius {}", pupil->cx, pupil->cy, pupil->radius)
                  : std::string("the whole band"),
            r, d.maxBlurPixels[0], d.maxBlurPixels[1], d.maxBlurPixels[2], d.samples[0], d.samples[1],
            d.samples[2], seconds));
        return defocusReferences.emplace(key, std::move(d.image)).first->second;
    }
    // The main view's: the tables' focus and viewer pupil, the run's radius scale.
    const RgbPlanes& MainDefocus() {
        return Defocus(reference, options, focusDepth, ViewerPupil(), options.hologram.radiusScale);
    }

    // Writes the image as sRGB PNG after `scale`, returns its path relative to outDir.
    std::string Save(const std::string& name, const RgbPlanes& image, double scale) const {
        std::string relative = "images/" + name + ".png";
        RgbPlanes display = Scaled(image, scale);
        PngWriteOptions png;
        png.srgbChunk = true;
        WritePng((fs::path(outDir) / relative).string(), ImageFromPlanes(display.channel, 8, Transfer::Srgb),
                 png);
        return relative;
    }
    std::string SaveMask(const std::string& name, const std::vector<uint8_t>& mask) const {
        std::string relative = "images/" + name + ".png";
        Image image(options.slm.width, options.slm.height, 1, 8);
        for (std::size_t p = 0; p < mask.size(); ++p) image.data8[p] = mask[p] ? 255 : 0;
        WritePng((fs::path(outDir) / relative).string(), image);
        return relative;
    }

    SeriesTiming Run(const std::string& label, const RunOptions& o, const std::vector<EvalView>& views,
                     const std::vector<int>& checkpoints,
                     const std::function<void(int, const std::vector<RgbPlanes>&)>& onCheckpoint) {
        log(fmt::format("{}: n_p = {}, n_h = {}, scatter {}, r = {}", label, o.render.points, o.render.frames,
                        o.render.scatter, o.hologram.radiusScale));
        auto start = std::chrono::steady_clock::now();
        SeriesTiming t = RunSeries(o, views, checkpoints, onCheckpoint);
        double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        Json s = Json::MakeObject();
        s["label"] = label;
        s["points"] = o.render.points;
        s["frames"] = o.render.frames;
        s["scatter"] = o.render.scatter;
        s["radius_scale"] = o.hologram.radiusScale;
        s["seconds"] = seconds;
        Json ms = Json::MakeObject();
        for (auto& [stage, value] : t.medianMs) ms[stage] = value;
        s["median_ms"] = ms;
        s["reconstruct_ms"] = t.reconstructMs;
        s["fragments_per_frame"] = t.fragmentsPerFrame;
        series.Push(s);
        return t;
    }

    void AddFigure(const std::string& name, const std::string& title, Json rows) {
        Json f = Json::MakeObject();
        f["name"] = name;
        f["title"] = title;
        f["rows"] = std::move(rows);
        figures.Push(f);
    }
};

Json Panel(const std::string& path, const std::string& label) {
    Json p = Json::MakeObject();
    p["path"] = path;
    p["label"] = label;
    return p;
}
Json FigureRow(const std::string& label, Json panels) {
    Json r = Json::MakeObject();
    r["label"] = label;
    r["panels"] = std::move(panels);
    return r;
}

double SeriesMs(const SeriesTiming& t, const char* stage) {
    auto it = t.medianMs.find(stage);
    return it == t.medianMs.end() ? 0.0 : it->second;
}

// ---- Experiments ----

void Converged(Context& ctx) {
    RunOptions o = ctx.options;
    o.render.points = ScaledPoints(ctx.eval.convergedPoints, ctx.eval);
    o.render.frames = ctx.eval.convergedFrames;
    o.render.seed = ctx.options.render.seed + 7919;  // independent of the series it is compared with
    ctx.Run("converged reference", o, {ctx.MainView()}, {o.render.frames},
            [&](int, const std::vector<RgbPlanes>& images) {
                double s = LeastSquaresScale(images[0].channel, ctx.reference.front.radiance.channel);
                ctx.converged = Scaled(images[0], s);
            });
}

void Table1(Context& ctx, EvalResults& results) {
    const EvalOptions& e = ctx.eval;
    ResultTable table("table1", "Table 1: quality against n_h and n_p",
                      WithDefocus({{"n_h", "n_h", -1},
                                   {"n_p", "n_p (paper)", -1},
                                   {"n_p_used", "n_p used", -1},
                                   {"psnr_srgb", "PSNR sRGB", 2},
                                   {"ssim_srgb", "SSIM sRGB", 3},
                                   {"flip", "FLIP", 3},
                                   {"psnr_linear", "PSNR lin", 2},
                                   {"ssim_linear", "SSIM lin", 3}},
                                  true,
                                  {{"ssim_converged", "SSIM vs conv.", 3},
                                   {"flip_converged", "FLIP vs conv.", 3},
                                   {"ms_per_frame", "ms/frame", 1},
                                   {"ms_total", "ms total", 0},
                                   {"paper_psnr", "paper PSNR", 3},
                                   {"paper_ssim", "paper SSIM", 3},
                                   {"paper_lpips", "paper LPIPS", 3}}));
    ResultTable curves("convergence", "Convergence: quality against n_h per n_p",
                       WithDefocus({{"n_p", "n_p (paper)", -1},
                                    {"n_h", "n_h", -1},
                                    {"psnr_srgb", "PSNR sRGB", 2},
                                    {"ssim_srgb", "SSIM sRGB", 3},
                                    {"flip", "FLIP", 3}},
                                   false,
                                   {{"psnr_converged", "PSNR vs conv.", 2},
                                    {"ssim_converged", "SSIM vs conv.", 3},
                                    {"flip_converged", "FLIP vs conv.", 3}}));
    const RgbPlanes& defocus = ctx.MainDefocus();
    const int maxFrames = e.frames.back();
    std::vector<int> checkpoints = e.frames;
    for (int n : {1, 2, 3, 5, 8, 12, 20, 32, 50, 75, 100, 150, 200, 300, 500, 1000})
        if (n <= maxFrames) checkpoints.push_back(n);
    std::sort(checkpoints.begin(), checkpoints.end());
    checkpoints.erase(std::unique(checkpoints.begin(), checkpoints.end()), checkpoints.end());

    std::map<std::pair<int, int64_t>, std::string> imagePaths;
    for (int64_t paperPoints : e.points) {
        RunOptions o = ctx.options;
        o.render.points = ScaledPoints(paperPoints, e);
        o.render.frames = maxFrames;
        std::map<int, std::pair<ImageScore, std::optional<ImageScore>>> scores;
        std::map<int, ImageScore> defocusScores;
        SeriesTiming t = ctx.Run(
            fmt::format("table1 n_p {}", PaperPoints(paperPoints)), o, {ctx.MainView()}, checkpoints,
            [&](int n, const std::vector<RgbPlanes>& images) {
                ImageScore s = ScoreImage(images[0], ctx.reference.front.radiance, e.flipPixelsPerDegree);
                defocusScores[n] = ScoreImage(images[0], defocus, e.flipPixelsPerDegree);
                std::optional<ImageScore> c;
                if (ctx.converged) c = ScoreImage(images[0], *ctx.converged, e.flipPixelsPerDegree);
                scores[n] = {s, c};
                if (std::find(e.frames.begin(), e.frames.end(), n) != e.frames.end())
                    imagePaths[{n, paperPoints}] =
                        ctx.Save(fmt::format("table1_np{}_nh{}", paperPoints, n), images[0], s.scale);
            });
        const double msPerFrame = SeriesMs(t, "total");
        for (int n : checkpoints) {
            auto& [s, c] = scores.at(n);
            curves.AddRow(
                Cells({paperPoints, int64_t(n), s.psnrSrgb, s.ssimSrgb, s.flip},
                      DefocusCells(defocusScores.at(n), false),
                      {c ? TableCell(c->psnrSrgb) : TableCell(), c ? TableCell(c->ssimSrgb) : TableCell(),
                       c ? TableCell(c->flip) : TableCell()}));
        }
        for (int n : e.frames) {
            auto& [s, c] = scores.at(n);
            auto paper = PaperTable1().find({n, paperPoints});
            bool known = paper != PaperTable1().end();
            table.AddRow(
                Cells({int64_t(n), paperPoints, o.render.points, s.psnrSrgb, s.ssimSrgb, s.flip, s.psnrLinear,
                       s.ssimLinear},
                      DefocusCells(defocusScores.at(n), true),
                      {c ? TableCell(c->ssimSrgb) : TableCell(), c ? TableCell(c->flip) : TableCell(),
                       msPerFrame, msPerFrame * n, known ? TableCell(paper->second.psnr) : TableCell(),
                       known ? TableCell(paper->second.ssim) : TableCell(),
                       known ? TableCell(paper->second.lpips) : TableCell()}));
        }
    }
    // Rows sorted by n_h, then n_p, as the paper's table.
    ResultTable sorted("table1", table.Title(), table.Columns());
    std::vector<std::size_t> order(table.Rows());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        return table.Number(a, "n_h") < table.Number(b, "n_h");
    });
    for (std::size_t i : order) {
        std::vector<TableCell> cells;
        for (const TableColumn& c : table.Columns()) {
            double v = table.Number(i, c.key);
            if (c.digits < 0)
                cells.push_back(int64_t(v));
            else
                cells.push_back(std::isnan(v) ? TableCell() : TableCell(v));
        }
        sorted.AddRow(cells);
    }
    sorted.caption = fmt::format(
        "Simulated at {} x {}; n_p (paper) is the full-size count, n_p used = n_p x {:.4g}. Scores against "
        "the "
        "pinhole render after the least-squares scale (FLIP: lower is better; the paper's third metric is "
        "LPIPS). "
        "ms/frame: one frame of three holograms on this machine.{}",
        ctx.options.slm.width, ctx.options.slm.height, e.pointsScale, kDefocusCaption);
    results.tables.push_back(sorted);
    curves.caption = std::string(
                         "Every checkpoint n_h of the Table 1 series; 'conv.': against the converged "
                         "reconstruction.") +
                     kDefocusCaption;
    results.tables.push_back(curves);

    // Figure 4: rows n_h, columns n_p.
    Json rows = Json::MakeArray();
    for (int n : e.frames) {
        Json panels = Json::MakeArray();
        for (int64_t p : e.points)
            panels.Push(Panel(imagePaths[{n, p}], fmt::format("n_p {}", PaperPoints(p))));
        rows.Push(FigureRow(fmt::format("n_h {}", n), panels));
    }
    ctx.AddFigure("fig4_time_multiplexing", "Time multiplexing (Table 1 / Figure 4)", rows);
}

void Table3(Context& ctx, EvalResults& results) {
    const EvalOptions& e = ctx.eval;
    ResultTable table("table3", "Table 3: radius scale r, quality and time",
                      WithDefocus({{"radius", "radius", -1},
                                   {"radius_scale", "r", 4},
                                   {"psnr_srgb", "PSNR sRGB", 2},
                                   {"ssim_srgb", "SSIM sRGB", 3},
                                   {"flip", "FLIP", 3},
                                   {"psnr_linear", "PSNR lin", 2},
                                   {"ssim_linear", "SSIM lin", 3}},
                                  true,
                                  {{"ms_per_frame", "ms/frame", 1},
                                   {"splat_ms", "splat ms", 1},
                                   {"fragments", "fragments/frame", 0},
                                   {"seconds_total", "s for n_h frames", 2},
                                   {"paper_psnr", "paper PSNR", 3},
                                   {"paper_ssim", "paper SSIM", 3},
                                   {"paper_lpips", "paper LPIPS", 3},
                                   {"paper_seconds", "paper s", 3}}));
    Json panels = Json::MakeArray();
    panels.Push(Panel("images/reference.png", "pinhole reference"));
    panels.Push(Panel("images/reference_defocus.png", "defocus reference"));
    for (double r : e.radiusScales) {
        // The disks' cone narrows with r: below the pupil's radius it sets the blur.
        const RgbPlanes& defocus =
            ctx.Defocus(ctx.reference, ctx.options, ctx.focusDepth, ctx.ViewerPupil(), r);
        ImageScore sd;
        RunOptions o = ctx.options;
        o.render.points = ScaledPoints(e.radiusPoints, e);
        o.render.frames = e.radiusFrames;
        o.hologram.radiusScale = r;
        ImageScore s;
        SeriesTiming t =
            ctx.Run(fmt::format("table3 {}", RadiusLabel(r)), o, {ctx.MainView()}, {o.render.frames},
                    [&](int, const std::vector<RgbPlanes>& images) {
                        s = ScoreImage(images[0], ctx.reference.front.radiance, e.flipPixelsPerDegree);
                        sd = ScoreImage(images[0], defocus, e.flipPixelsPerDegree);
                        panels.Push(Panel(ctx.Save(fmt::format("table3_r{}", r), images[0], s.scale),
                                          RadiusLabel(r)));
                    });
        auto paper = PaperTable3(r);
        const double ms = SeriesMs(t, "total");
        table.AddRow(Cells({RadiusLabel(r), r, s.psnrSrgb, s.ssimSrgb, s.flip, s.psnrLinear, s.ssimLinear},
                           DefocusCells(sd, true),
                           {ms, SeriesMs(t, "splat"), t.fragmentsPerFrame, ms * o.render.frames * 1e-3,
                            paper ? TableCell(paper->first.psnr) : TableCell(),
                            paper ? TableCell(paper->first.ssim) : TableCell(),
                            paper ? TableCell(paper->first.lpips) : TableCell(),
                            paper ? TableCell(paper->second) : TableCell()}));
    }
    table.caption = fmt::format(
        "n_p (paper) {} ({} used), n_h {}; the paper: n_p 4e6, n_h 100, RTX 4090.{} Each r has its own: the "
        "disks' cone r tan(theta_k) narrows the blur once it is narrower than the pupil.",
        PaperPoints(e.radiusPoints), ScaledPoints(e.radiusPoints, e), e.radiusFrames, kDefocusCaption);
    results.tables.push_back(table);
    Json rows = Json::MakeArray();
    rows.Push(FigureRow("", panels));
    ctx.AddFigure("fig8_radius", "Radius scale (Table 3 / Figure 8)", rows);
}

void Table4(Context& ctx, EvalResults& results) {
    const EvalOptions& e = ctx.eval;
    ResultTable table("table4", "Table 4: raycast against viewports:K, equal n_p and n_h",
                      WithDefocus({{"method", "method", -1},
                                   {"psnr_srgb", "PSNR sRGB", 2},
                                   {"ssim_srgb", "SSIM sRGB", 3},
                                   {"flip", "FLIP", 3},
                                   {"psnr_linear", "PSNR lin", 2},
                                   {"ssim_linear", "SSIM lin", 3}},
                                  true,
                                  {{"scatter_ms", "scatter ms", 2},
                                   {"ms_per_frame", "ms/frame", 1},
                                   {"paper_psnr", "paper PSNR", 3},
                                   {"paper_ssim", "paper SSIM", 3},
                                   {"paper_lpips", "paper LPIPS", 3}}));
    const RgbPlanes& defocus = ctx.MainDefocus();
    std::vector<std::string> methods;
    for (int k : e.viewports) methods.push_back(fmt::format("viewports:{}", k));
    methods.push_back("raycast");
    Json panels = Json::MakeArray();
    for (const std::string& method : methods) {
        RunOptions o = ctx.options;
        o.render.points = ScaledPoints(e.viewportPoints, e);
        o.render.frames = e.viewportFrames;
        SetScatterMethod(o.render, method);
        ImageScore s, sd;
        SeriesTiming t =
            ctx.Run("table4 " + method, o, {ctx.MainView()}, {o.render.frames},
                    [&](int, const std::vector<RgbPlanes>& images) {
                        s = ScoreImage(images[0], ctx.reference.front.radiance, e.flipPixelsPerDegree);
                        sd = ScoreImage(images[0], defocus, e.flipPixelsPerDegree);
                        std::string name = method == "raycast" ? "raycast" : "viewports" + method.substr(10);
                        panels.Push(Panel(ctx.Save("table4_" + name, images[0], s.scale), method));
                    });
        auto paper = PaperTable4(method == "raycast" ? 0 : o.render.viewportGrid);
        table.AddRow(Cells(
            {method, s.psnrSrgb, s.ssimSrgb, s.flip, s.psnrLinear, s.ssimLinear}, DefocusCells(sd, true),
            {SeriesMs(t, "scatter"), SeriesMs(t, "total"), paper ? TableCell(paper->psnr) : TableCell(),
             paper ? TableCell(paper->ssim) : TableCell(), paper ? TableCell(paper->lpips) : TableCell()}));
    }
    table.caption = fmt::format(
        "n_p (paper) {} ({} used), n_h {}; viewports:K views at render.gbuffer_scale = {} of the SLM.{}",
        PaperPoints(e.viewportPoints), ScaledPoints(e.viewportPoints, e), e.viewportFrames,
        ctx.options.render.gbufferScale, kDefocusCaption);
    results.tables.push_back(table);
    Json rows = Json::MakeArray();
    rows.Push(FigureRow("", panels));
    ctx.AddFigure("fig9_viewports", "Scattering methods (Table 4 / Figure 9)", rows);
}

void Fig5(Context& ctx, EvalResults& results) {
    const EvalOptions& e = ctx.eval;
    ResultTable table("fig5", "Figure 5: colour channel selection at equal points",
                      WithDefocus({{"channel_select", "channels", -1},
                                   {"psnr_srgb", "PSNR sRGB", 2},
                                   {"ssim_srgb", "SSIM sRGB", 3},
                                   {"flip", "FLIP", 3},
                                   {"psnr_linear", "PSNR lin", 2},
                                   {"ssim_linear", "SSIM lin", 3}},
                                  true,
                                  {{"colour_pixels", "coloured px", -1},
                                   {"colour_psnr_srgb", "coloured PSNR sRGB", 2},
                                   {"colour_flip", "coloured FLIP", 3},
                                   {"colour_psnr_srgb_defocus", "coloured PSNR sRGB dof", 2},
                                   {"colour_flip_defocus", "coloured FLIP dof", 3}}));
    const RgbPlanes& defocus = ctx.MainDefocus();
    // Where the choice matters: saturated pixels of the reference (the channels differ by more
    // than half of the largest), e.g. the demo's green and red bunnies, not its white wall.
    const RgbPlanes& reference = ctx.reference.front.radiance;
    std::vector<uint8_t> coloured(reference.channel[0].size(), 0);
    int64_t colouredCount = 0;
    for (std::size_t p = 0; p < coloured.size(); ++p) {
        float hi = std::max(
            {reference.channel[0].data[p], reference.channel[1].data[p], reference.channel[2].data[p]});
        float lo = std::min(
            {reference.channel[0].data[p], reference.channel[1].data[p], reference.channel[2].data[p]});
        coloured[p] = hi > 0.0f && hi - lo > 0.5f * hi;
        colouredCount += coloured[p];
    }
    Json panels = Json::MakeArray();
    panels.Push(Panel("images/reference.png", "pinhole reference"));
    panels.Push(Panel("images/reference_defocus.png", "defocus reference"));
    for (ChannelSelect select : {ChannelSelect::Importance, ChannelSelect::Even}) {
        const std::string name = select == ChannelSelect::Even ? "even" : "importance";
        RunOptions o = ctx.options;
        o.render.points = ScaledPoints(e.channelPoints, e);
        o.render.frames = e.channelFrames;
        o.render.channelSelect = select;
        ImageScore s, sd;
        std::pair<double, double> region, regionDefocus;
        ctx.Run("fig5 " + name, o, {ctx.MainView()}, {o.render.frames},
                [&](int, const std::vector<RgbPlanes>& images) {
                    s = ScoreImage(images[0], ctx.reference.front.radiance, e.flipPixelsPerDegree);
                    sd = ScoreImage(images[0], defocus, e.flipPixelsPerDegree);
                    region =
                        RegionScores(Scaled(images[0], s.scale), reference, coloured, e.flipPixelsPerDegree);
                    // The same (pinhole-saturated) pixels, against the defocus reference.
                    regionDefocus =
                        RegionScores(Scaled(images[0], sd.scale), defocus, coloured, e.flipPixelsPerDegree);
                    panels.Push(Panel(ctx.Save("fig5_" + name, images[0], s.scale),
                                      name == "even" ? "even split" : "importance sampled"));
                });
        table.AddRow(
            Cells({name, s.psnrSrgb, s.ssimSrgb, s.flip, s.psnrLinear, s.ssimLinear}, DefocusCells(sd, true),
                  {colouredCount, region.first, region.second, regionDefocus.first, regionDefocus.second}));
    }
    table.caption = fmt::format(
        "n_p (paper) {} ({} used) per frame, n_h {}, as the paper's Figure 5. Coloured: the "
        "reference's saturated pixels, where the channel choice matters (the pinhole's, for both "
        "references).{}",
        PaperPoints(e.channelPoints), ScaledPoints(e.channelPoints, e), e.channelFrames, kDefocusCaption);
    results.tables.push_back(table);
    Json rows = Json::MakeArray();
    rows.Push(FigureRow("", panels));
    ctx.AddFigure("fig5_color_selection", "Colour channel selection (Figure 5)", rows);
}

// ---- Figure 6's purpose-built scene (eval.fig6_scene = "bar") ----
//
// A narrow dark bar close to the camera in front of a white wall that fills the view, lit from
// the front. Through a pupil at the aperture's edge the bar moves against the wall and uncovers
// a strip of wall, as tall as the image, that the projection centre cannot see: gbuffer has no
// points there, raycast does. The depths are chosen so that the scene's parallax across the
// circle of confusion (what raycast samples and the occlusion rays test) matches the
// hologram's (what the reconstruction shows, from the remapped depths):
//   scene:    r_c (1 / d_bar - 1 / d_wall) (H / 2) / tan(fov_y / 2) = 0.0711 x 0.75 x 540 / 0.287
//             = 100 pixels at 1080 rows, per unit of the pupil's offset (lens fraction);
//   hologram: tan(theta_green) (S(t_wall) - S(t_bar)) d_max / p = 0.0579 x 0.854 x 9 mm / 4.5 um
//             = 99 pixels (t_bar = (1 - 0.05) / (4 - 0.05), S(t) = t^2 (3 - 2t) = 0.146),
// both proportional to the miniature's scale; the bar's d' (0.146 d_max) keeps its disks a few
// pixels wide. At 256 x 144 and a pupil at 0.75 of the band the strip is about 10 pixels wide
// on each side of the bar (green; 12 red, 8.5 blue), the bar 40 pixels wide.
constexpr double kBarDepth = 1.0, kBarHalfWidth = 0.08, kBarHalfHeight = 1.0;
constexpr double kWallDepth = 4.0, kWallHalfWidth = 8.0, kWallHalfHeight = 5.0;
constexpr double kBarNear = 0.05, kBarFovY = 32.0;

// Writes the scene (OBJ + MTL) into `dir`; returns the OBJ's path.
std::string WriteBarScene(const fs::path& dir) {
    CreateOutputDirectory(dir.string());
    const fs::path obj = dir / "fig6_bar.obj", mtl = dir / "fig6_bar.mtl";
    std::string m =
        "# holo eval: Figure 6's scene (src/holo/eval/evaluation.cpp)\n"
        "newmtl bar\nKd 0.15 0.15 0.15\nnewmtl wall\nKd 0.8 0.8 0.8\n";
    // Two quads facing the camera (+z), counter-clockwise seen from it. The bar is a single
    // quad, not a box: the reference's second layer behind it is then the wall.
    auto quad = [](double hw, double hh, double z) {
        return fmt::format("v {0} {1} {4}\nv {2} {1} {4}\nv {2} {3} {4}\nv {0} {3} {4}\n", -hw, -hh, hw, hh,
                           z);
    };
    std::string o = "# holo eval: Figure 6's scene (src/holo/eval/evaluation.cpp)\nmtllib fig6_bar.mtl\n";
    o += quad(kBarHalfWidth, kBarHalfHeight, -kBarDepth) + quad(kWallHalfWidth, kWallHalfHeight, -kWallDepth);
    o += "vn 0 0 1\nusemtl bar\nf 1//1 2//1 3//1 4//1\nusemtl wall\nf 5//1 6//1 7//1 8//1\n";
    WriteFileAtomically(mtl.string(), [&](AtomicFile& f) { f.Write(m); });
    WriteFileAtomically(obj.string(), [&](AtomicFile& f) { f.Write(o); });
    return obj.string();
}

// The run options of the bar scene: the miniature's SLM and hologram, the scene's camera,
// depth range and light (one directional light along the view: the bar's shadow on the wall
// is its orthographic footprint, well inside its silhouette, so the uncovered strips are lit).
RunOptions BarSceneOptions(const RunOptions& miniature, const std::string& file) {
    RunOptions o = miniature;
    // The wall (d' = d_max) at least 2 d_max in front of the SLM. A phase-only SLM has a uniform
    // amplitude: on a plane close to it (z = z_w - d_max = 1 mm in the default configuration,
    // 0.13 mm in the test's miniature) the reconstruction keeps little of the image's contrast,
    // the dark bar comes out as bright as the wall and an empty strip of wall is filled with
    // light. Further away every point's light covers many SLM pixels and the contrast survives.
    o.hologram.wrpDistance = std::max(miniature.hologram.wrpDistance, 3.0 * miniature.hologram.dMax);
    o.scene.file = file;
    o.scene.dNear = kBarNear, o.scene.dFar = kWallDepth;
    o.scene.hasCamera = true;
    o.scene.cameraPosition = {0, 0, 0}, o.scene.cameraTarget = {0, 0, -1}, o.scene.cameraUp = {0, 1, 0};
    o.scene.fovY = kBarFovY;
    LightOptions light;
    light.type = LightOptions::Type::Directional;
    light.direction = {0, 0, -1};
    o.scene.lights = {light};
    return o;
}

void Fig6(Context& ctx, EvalResults& results) {
    const EvalOptions& e = ctx.eval;
    ResultTable table("fig6", "Figure 6: gbuffer against raycast where only an off-axis eye sees",
                      {{"method", "method", -1},
                       {"side", "pupil", -1},
                       {"region_pixels", "region px", -1},
                       {"region_psnr_srgb", "region PSNR sRGB", 2},
                       {"region_flip", "region FLIP", 3},
                       {"region_brightness", "region brightness", 3},
                       {"psnr_srgb", "PSNR sRGB", 2},
                       {"ssim_srgb", "SSIM sRGB", 3},
                       {"flip", "FLIP", 3},
                       {"psnr_srgb_defocus", "PSNR sRGB dof", 2},
                       {"ssim_srgb_defocus", "SSIM sRGB dof", 3},
                       {"flip_defocus", "FLIP dof", 3},
                       {"region_brightness_defocus", "region brightness dof", 3},
                       {"corr_geometric", "corr. geometric", 3},
                       {"corr_mirrored", "corr. mirrored", 3}});
    // The scene: the run's (with its reference and focus) or the bar scene (its own).
    const bool bar = e.fig6Scene == "bar";
    RunOptions base = ctx.options;
    PinholeReference barReference;
    double focusDepth = ctx.focusDepth, focusZ = ctx.focusZ;
    if (bar) {
        base = BarSceneOptions(ctx.options, WriteBarScene(fs::path(ctx.outDir) / "scenes"));
        PointPipeline pipeline(base);
        barReference = RenderPinholeReference(pipeline, base);
        focusDepth = MedianRemappedDepth(barReference, base);  // the wall
        focusZ = base.hologram.wrpDistance - focusDepth;
        ctx.log(fmt::format("fig6: bar scene, focus d' = {:.3f} mm (z = {:.3f} mm)", focusDepth * 1e3,
                            focusZ * 1e3));
    }
    const PinholeReference& reference = bar ? barReference : ctx.reference;

    const double rho = e.pupilRadius, edge = 1.0 - rho;
    const std::vector<std::pair<std::string, double>> sides{{"left", -edge}, {"right", edge}};
    std::vector<EvalView> views;
    for (auto& [name, x] : sides) views.push_back({focusZ, Pupil{x, 0.0, rho}});
    const std::vector<std::string> methods{"gbuffer", "raycast"};
    std::vector<std::vector<RgbPlanes>> images(methods.size());
    for (std::size_t m = 0; m < methods.size(); ++m) {
        RunOptions o = base;
        o.render.points = ScaledPoints(e.offAxisPoints, e);
        o.render.frames = e.offAxisFrames;
        SetScatterMethod(o.render, methods[m]);
        ctx.Run("fig6 " + methods[m], o, views, {o.render.frames},
                [&](int, const std::vector<RgbPlanes>& averaged) { images[m] = averaged; });
    }
    // The off-axis reference of each pupil, with the parallax of geometric optics: a pupil at +x
    // passes the waves travelling towards +x, which cross the focus plane d' - d'_f to the +x side
    // of a point d' behind it (reference.h). The view with the opposite parallax is kept only to
    // check that the reconstructions agree with geometric optics (the correlation columns).
    std::vector<OffAxisView> refs, mirrored;
    std::vector<const RgbPlanes*> defocusRefs;
    for (auto& side : sides) {
        refs.push_back(OffAxisReference(reference, base, side.second, focusDepth, +1));
        mirrored.push_back(OffAxisReference(reference, base, side.second, focusDepth, -1));
        // The defocus-aware view through the same pupil: OffAxisReference is its limit for a
        // small pupil; this one has the pupil's blur too.
        defocusRefs.push_back(&ctx.Defocus(reference, base, focusDepth, Pupil{side.second, 0.0, rho},
                                           base.hologram.radiusScale));
    }
    Json rows = Json::MakeArray(), refPanels = Json::MakeArray(), maskPanels = Json::MakeArray();
    if (bar) refPanels.Push(Panel(ctx.Save("fig6_bar_pinhole", reference.front.radiance, 1.0), "pinhole"));
    for (std::size_t k = 0; k < sides.size(); ++k) {
        const std::string& side = sides[k].first;
        refPanels.Push(
            Panel(ctx.Save("fig6_reference_" + side, refs[k].image, 1.0), "reference, " + side + " pupil"));
        refPanels.Push(Panel(ctx.Save("fig6_reference_defocus_" + side, *defocusRefs[k], 1.0),
                             "defocus reference, " + side + " pupil"));
        maskPanels.Push(
            Panel(ctx.SaveMask("fig6_region_" + side, refs[k].offAxisOnly), "off-axis-only region, " + side));
    }
    rows.Push(FigureRow("reference", refPanels));
    for (std::size_t m = 0; m < methods.size(); ++m) {
        Json panels = Json::MakeArray();
        double sums[4] = {0, 0, 0, 0};
        for (std::size_t k = 0; k < sides.size(); ++k) {
            const OffAxisView& ref = refs[k];
            ImageScore whole = ScoreImage(images[m][k], ref.image, e.flipPixelsPerDegree);
            RgbPlanes scaled = Scaled(images[m][k], whole.scale);
            RealPlane flipMap = FlipErrorMap(scaled.channel, ref.image.channel, {e.flipPixelsPerDegree});
            double squared = 0.0, lumImage = 0.0, lumRef = 0.0;
            int64_t count = 0;
            for (std::size_t p = 0; p < ref.offAxisOnly.size(); ++p) {
                if (!ref.offAxisOnly[p]) continue;
                ++count;
                for (int c = 0; c < kChannels; ++c) {
                    double d =
                        SrgbEncode(scaled.channel[c].data[p]) - SrgbEncode(ref.image.channel[c].data[p]);
                    squared += d * d;
                }
                lumImage += Luminance(scaled, p), lumRef += Luminance(ref.image, p);
            }
            double psnr = count ? 10.0 * std::log10(1.0 / std::max(1e-12, squared / (3.0 * count))) : NAN;
            double flip = MaskedMean(flipMap, ref.offAxisOnly);
            double brightness = lumRef > 0 ? lumImage / lumRef : NAN;
            const RgbPlanes& defocusRef = *defocusRefs[k];
            ImageScore wholeDefocus = ScoreImage(images[m][k], defocusRef, e.flipPixelsPerDegree);
            double lumDefocusImage = 0.0, lumDefocusRef = 0.0;
            for (std::size_t p = 0; p < ref.offAxisOnly.size(); ++p)
                if (ref.offAxisOnly[p])
                    lumDefocusImage += wholeDefocus.scale * Luminance(images[m][k], p),
                        lumDefocusRef += Luminance(defocusRef, p);
            double brightnessDefocus = lumDefocusRef > 0 ? lumDefocusImage / lumDefocusRef : NAN;
            const double corr = LuminanceCorrelation(images[m][k], ref.image),
                         corrMirrored = LuminanceCorrelation(images[m][k], mirrored[k].image);
            if (!(corr > corrMirrored))
                ctx.log(
                    fmt::format("fig6: {}, {} pupil: the view correlates better with the mirrored "
                                "parallax ({:.3f}) than with geometric optics ({:.3f})",
                                methods[m], sides[k].first, corrMirrored, corr));
            table.AddRow({methods[m], sides[k].first, count, psnr, flip, brightness, whole.psnrSrgb,
                          whole.ssimSrgb, whole.flip, wholeDefocus.psnrSrgb, wholeDefocus.ssimSrgb,
                          wholeDefocus.flip, brightnessDefocus, corr, corrMirrored});
            sums[0] += psnr, sums[1] += flip, sums[2] += brightness, sums[3] += double(count);
            panels.Push(Panel(
                ctx.Save(fmt::format("fig6_{}_{}", methods[m], sides[k].first), images[m][k], whole.scale),
                methods[m] + ", " + sides[k].first + " pupil"));
        }
        const double n = double(sides.size());
        table.AddRow({methods[m], std::string("mean"), int64_t(sums[3] / n), sums[0] / n, sums[1] / n,
                      sums[2] / n, TableCell(), TableCell(), TableCell(), TableCell(), TableCell(),
                      TableCell(), TableCell(), TableCell(), TableCell()});
        rows.Push(FigureRow(methods[m], panels));
    }
    rows.Push(FigureRow("region", maskPanels));
    table.caption = fmt::format(
        "{}. Pupils of radius {} (fraction of the band) centred at x = -/+{} on the focus d' = {:.3f} mm, "
        "n_p (paper) {} ({} used), n_h {}. Region: pixels that the front surfaces leave empty in the "
        "off-axis view and the surfaces behind fill (hidden from the projection centre); the view shifts "
        "each surface by (d' - d'_f) tan(alpha) with the parallax of geometric optics (a near surface "
        "moves away from the pupil's side). Region brightness: the reconstruction's luminance there over "
        "the reference's, after the whole-image least-squares scale. corr.: luminance correlation of the "
        "whole reconstruction with that view (geometric) and with the view of the opposite parallax "
        "(mirrored). 'dof' columns (JSON *_defocus): the whole image against the defocus-aware view "
        "through the same pupil (its blur as well as its parallax), and the region's brightness against "
        "that view (docs/evaluation.md).",
        bar ? fmt::format("Scene: the bar in front of a lit wall (eval.fig6_scene = \"bar\", "
                          "scenes/fig6_bar.obj), WRP at {:.2f} mm",
                          base.hologram.wrpDistance * 1e3)
            : std::string("Scene: the run's scene"),
        rho, edge, focusDepth * 1e3, PaperPoints(e.offAxisPoints), ScaledPoints(e.offAxisPoints, e),
        e.offAxisFrames);
    results.tables.push_back(table);
    ctx.AddFigure("fig6_scattering", "gbuffer against raycast, off-axis pupils (Figure 6)", rows);
}

void Fig7(Context& ctx, EvalResults& results) {
    const EvalOptions& e = ctx.eval;
    RunOptions deep = ctx.options;
    deep.hologram.dMin *= e.depthFactor;
    deep.hologram.dMax *= e.depthFactor;
    // Keep the deepest point in front of the SLM, as the configured z_w / d_max do.
    const double ratio =
        ctx.options.hologram.dMax > 0 ? ctx.options.hologram.wrpDistance / ctx.options.hologram.dMax : 1.0;
    deep.hologram.wrpDistance = std::max(ctx.options.hologram.wrpDistance, deep.hologram.dMax * ratio);
    const double depths[2] = {RemappedDepthQuantile(ctx.reference, deep, 0.02),
                              RemappedDepthQuantile(ctx.reference, deep, 0.98)};
    const char* names[2] = {"front", "back"};
    ResultTable table("fig7", "Figure 7: large depth range, focus on front and back, per radius",
                      {{"radius", "radius", -1},
                       {"radius_scale", "r", 4},
                       {"focus", "focus", -1},
                       {"focus_depth_mm", "d' mm", 3},
                       {"psnr_srgb", "PSNR sRGB", 2},
                       {"ssim_srgb", "SSIM sRGB", 3},
                       {"flip", "FLIP", 3},
                       {"psnr_srgb_defocus", "PSNR sRGB dof", 2},
                       {"ssim_srgb_defocus", "SSIM sRGB dof", 3},
                       {"flip_defocus", "FLIP dof", 3},
                       {"ms_per_frame", "ms/frame", 1},
                       {"splat_ms", "splat ms", 1},
                       {"fragments", "fragments/frame", 0}});
    Json panels[2] = {Json::MakeArray(), Json::MakeArray()};
    for (double r : e.depthRadiusScales) {
        RunOptions o = deep;
        o.render.points = ScaledPoints(e.depthPoints, e);
        o.render.frames = e.depthFrames;
        o.hologram.radiusScale = r;
        ImageScore scores[2], defocusScores[2];
        std::string paths[2];
        const RgbPlanes* defocus[2];
        for (int k = 0; k < 2; ++k) {
            defocus[k] = &ctx.Defocus(ctx.reference, deep, depths[k], ctx.ViewerPupil(), r);
            if (r == e.depthRadiusScales.front())
                ctx.Save(fmt::format("fig7_reference_defocus_{}", names[k]), *defocus[k], 1.0);
        }
        std::vector<EvalView> views{{deep.hologram.wrpDistance - depths[0], ctx.ViewerPupil()},
                                    {deep.hologram.wrpDistance - depths[1], ctx.ViewerPupil()}};
        SeriesTiming t = ctx.Run(
            fmt::format("fig7 {}", RadiusLabel(r)), o, views, {o.render.frames},
            [&](int, const std::vector<RgbPlanes>& images) {
                for (int k = 0; k < 2; ++k) {
                    scores[k] = ScoreImage(images[k], ctx.reference.front.radiance, e.flipPixelsPerDegree);
                    defocusScores[k] = ScoreImage(images[k], *defocus[k], e.flipPixelsPerDegree);
                    paths[k] = ctx.Save(fmt::format("fig7_r{}_{}", r, names[k]), images[k], scores[k].scale);
                }
            });
        const double ms = SeriesMs(t, "total");
        for (int k = 0; k < 2; ++k) {
            table.AddRow({RadiusLabel(r), r, std::string(names[k]), depths[k] * 1e3, scores[k].psnrSrgb,
                          scores[k].ssimSrgb, scores[k].flip, defocusScores[k].psnrSrgb,
                          defocusScores[k].ssimSrgb, defocusScores[k].flip, ms, SeriesMs(t, "splat"),
                          t.fragmentsPerFrame});
            panels[k].Push(Panel(paths[k], fmt::format("{}, {:.0f} ms/frame", RadiusLabel(r), ms)));
        }
    }
    table.caption = fmt::format(
        "Depth range d' in [{:.2f}, {:.2f}] mm ({} x the configured one), WRP at {:.2f} mm; n_p (paper) {} "
        "({} used), "
        "n_h {}. Scores against the all-in-focus pinhole render, so the parts out of focus count as errors; "
        "the 'dof' columns (JSON *_defocus) score against the defocus-aware reference of each focus and r "
        "(images/fig7_reference_defocus_*.png for the first r), where they do not.",
        deep.hologram.dMin * 1e3, deep.hologram.dMax * 1e3, e.depthFactor, deep.hologram.wrpDistance * 1e3,
        PaperPoints(e.depthPoints), ScaledPoints(e.depthPoints, e), e.depthFrames);
    results.tables.push_back(table);
    Json rows = Json::MakeArray();
    rows.Push(FigureRow("focus front", panels[0]));
    rows.Push(FigureRow("focus back", panels[1]));
    ctx.AddFigure("fig7_depth", "Large depth range: focus front and back per radius (Figure 7)", rows);
}

}  // namespace

ImageScore ScoreImage(const RgbPlanes& image, const RgbPlanes& reference, double flipPixelsPerDegree) {
    ImageScore score;
    QualityOptions q;
    q.leastSquaresScale = true;
    q.dataRange = 1.0;
    q.space = QualitySpace::Linear;
    Quality linear = CompareImages(image.channel, reference.channel, q);
    q.space = QualitySpace::Srgb;
    Quality srgb = CompareImages(image.channel, reference.channel, q);
    score.scale = linear.scale;
    score.psnrLinear = linear.psnr, score.ssimLinear = linear.ssim;
    score.psnrSrgb = srgb.psnr, score.ssimSrgb = srgb.ssim;
    RgbPlanes scaled = Scaled(image, linear.scale);
    score.flip = MeanFlip(scaled.channel, reference.channel, {flipPixelsPerDegree});
    return score;
}

const ResultTable* EvalResults::Find(const std::string& name) const {
    for (const ResultTable& t : tables)
        if (t.Name() == name) return &t;
    return nullptr;
}

EvalResults RunEvaluation(const RunOptions& base, const EvalOptions& eval, const std::string& outDir,
                          const std::function<void(const std::string&)>& log) {
    auto start = std::chrono::steady_clock::now();
    Context ctx{eval, MiniatureOptions(base, eval), outDir, log, {}};
    fs::create_directories(fs::path(outDir) / "images");
    {
        PointPipeline pipeline(ctx.options);
        ctx.reference = RenderPinholeReference(pipeline, ctx.options);
    }
    ctx.focusDepth = eval.focusDepth >= 0 ? eval.focusDepth * eval.depthScale
                                          : MedianRemappedDepth(ctx.reference, ctx.options);
    ctx.focusZ = ctx.options.hologram.wrpDistance - ctx.focusDepth;
    ctx.Save("reference", ctx.reference.front.radiance, 1.0);
    log(fmt::format("reference: pinhole render {} x {}, focus d' = {:.3f} mm (z = {:.3f} mm from the SLM)",
                    ctx.options.slm.width, ctx.options.slm.height, ctx.focusDepth * 1e3, ctx.focusZ * 1e3));

    // The defocus-aware reference of the main view (the tables' focus, the viewer pupil), saved
    // whenever an experiment that scores against it runs.
    if (eval.Runs("table1") || eval.Runs("table3") || eval.Runs("table4") || eval.Runs("fig5"))
        ctx.Save("reference_defocus", ctx.MainDefocus(), 1.0);

    EvalResults results;
    if (eval.Runs("table1")) {
        Converged(ctx);
        if (ctx.converged) ctx.Save("converged", *ctx.converged, 1.0);
        Table1(ctx, results);
    }
    if (eval.Runs("table3")) Table3(ctx, results);
    if (eval.Runs("table4")) Table4(ctx, results);
    if (eval.Runs("fig5")) Fig5(ctx, results);
    if (eval.Runs("fig6")) Fig6(ctx, results);
    if (eval.Runs("fig7")) Fig7(ctx, results);

    Json& root = results.json = Json::MakeObject();
    MachineInfo machine = DescribeMachine();
    root["machine"]["cpu"] = machine.cpu;
    root["machine"]["cores"] = machine.cores;
    root["machine"]["simd"] = ActiveSimdTarget();
    root["mode"] = eval.mode;
    Json setup = Json::MakeObject();
    setup["scene"] = base.scene.file.empty() ? std::string("demo") : base.scene.file;
    setup["slm"] = fmt::format("{} x {} at {} um", ctx.options.slm.width, ctx.options.slm.height,
                               ctx.options.slm.pitch * 1e6);
    setup["configured_slm"] = fmt::format("{} x {}", base.slm.width, base.slm.height);
    setup["slm_scale"] = eval.slmScale;
    setup["depth_scale"] = eval.depthScale;
    setup["points_scale"] = eval.pointsScale;
    setup["wrp_distance_mm"] = ctx.options.hologram.wrpDistance * 1e3;
    setup["d_min_mm"] = ctx.options.hologram.dMin * 1e3;
    setup["d_max_mm"] = ctx.options.hologram.dMax * 1e3;
    setup["focus_depth_mm"] = ctx.focusDepth * 1e3;
    setup["focus_distance_mm"] = ctx.focusZ * 1e3;
    setup["viewer_pupil"] = eval.viewerPupil;
    setup["flip_pixels_per_degree"] = eval.flipPixelsPerDegree;
    setup["seed"] = int64_t(ctx.options.render.seed);
    setup["occlusion"] = ctx.options.render.occlusion;
    root["setup"] = setup;
    Json tables = Json::MakeObject();
    for (const ResultTable& t : results.tables) tables[t.Name()] = t.ToJson();
    root["tables"] = tables;
    root["figures"] = ctx.figures;
    root["series"] = ctx.series;
    root["images"]["reference"] = "images/reference.png";
    if (fs::exists(fs::path(outDir) / "images" / "reference_defocus.png"))
        root["images"]["reference_defocus"] = "images/reference_defocus.png";
    if (ctx.converged) root["images"]["converged"] = "images/converged.png";
    results.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    root["seconds"] = results.seconds;
    results.setupText = fmt::format(
        "scene {}; SLM {} x {} at {} um (the configured {} x {} scaled by {}), WRP at {:.3f} mm, d' in "
        "[{:.3f}, {:.3f}] mm "
        "(depth scale {}), points x {} (tables give the full-size n_p); focus d' = {:.3f} mm (z = {:.3f} mm "
        "from the SLM); "
        "viewer pupil {} of the band; render.occlusion = {}; FLIP at {} pixels per degree; seed {}. Scores "
        "against two references: the all-in-focus pinhole render and the defocus-aware view (what an eye "
        "focused on the reconstruction's plane sees through its pupil, geometric optics; 'dof' columns, "
        "JSON keys *_defocus).",
        base.scene.file.empty() ? std::string("demo") : base.scene.file, ctx.options.slm.width,
        ctx.options.slm.height, ctx.options.slm.pitch * 1e6, base.slm.width, base.slm.height, eval.slmScale,
        ctx.options.hologram.wrpDistance * 1e3, ctx.options.hologram.dMin * 1e3,
        ctx.options.hologram.dMax * 1e3, eval.depthScale, eval.pointsScale, ctx.focusDepth * 1e3,
        ctx.focusZ * 1e3, eval.viewerPupil, ctx.options.render.occlusion ? "true" : "false",
        eval.flipPixelsPerDegree, ctx.options.render.seed);
    return results;
}

}  // namespace holo
