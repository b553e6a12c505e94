// eval.json, the table files and report.md of `holo eval` (WriteEvalOutputs).
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>

#include "holo/eval/evaluation.h"
#include "holo/io/file.h"
#include "holo/splat/tile.h"
#include "holo/util/timing.h"

namespace holo {

namespace fs = std::filesystem;

namespace {

std::string Yes(bool b) { return b ? "yes" : "**no**"; }

// The trends the paper reports, checked on the simulated tables: one line each.
std::vector<std::string> TrendChecks(const EvalResults& results) {
    std::vector<std::string> lines;
    if (const ResultTable* t = results.Find("table1")) {
        // For each n_p, SSIM over increasing n_h.
        std::map<int64_t, std::vector<std::pair<double, double>>> byPoints;
        for (std::size_t r = 0; r < t->Rows(); ++r)
            byPoints[int64_t(t->Number(r, "n_p"))].push_back(
                {t->Number(r, "n_h"), t->Number(r, "ssim_srgb")});
        int grows = 0, total = 0;
        for (auto& [np, values] : byPoints) {
            std::sort(values.begin(), values.end());
            ++total;
            bool ok = true;
            for (std::size_t k = 1; k < values.size(); ++k) ok &= values[k].second > values[k - 1].second;
            grows += ok;
        }
        lines.push_back(fmt::format("Table 1: SSIM (sRGB) grows with n_h at fixed n_p for {} of {} n_p: {}",
                                    grows, total, Yes(grows == total)));
        // Against the defocus-aware reference, where correct defocus is not an error: the best
        // cell's scores against both references side by side.
        std::size_t best = 0;
        for (std::size_t r = 1; r < t->Rows(); ++r)
            if (t->Number(r, "n_h") * 1e12 + t->Number(r, "n_p") >
                t->Number(best, "n_h") * 1e12 + t->Number(best, "n_p"))
                best = r;
        if (t->Rows())
            lines.push_back(
                fmt::format("Table 1 at n_h {}, n_p {}: PSNR {:.2f} dB against the pinhole, {:.2f} dB "
                            "against the defocus-aware "
                            "reference; SSIM {:.3f} and {:.3f}; FLIP {:.3f} and {:.3f}",
                            t->Number(best, "n_h"), t->Number(best, "n_p"), t->Number(best, "psnr_srgb"),
                            t->Number(best, "psnr_srgb_defocus"), t->Number(best, "ssim_srgb"),
                            t->Number(best, "ssim_srgb_defocus"), t->Number(best, "flip"),
                            t->Number(best, "flip_defocus")));
    }
    if (const ResultTable* t = results.Find("fig5"); t && t->Rows() == 2) {
        bool ssim = t->Number(0, "ssim_srgb") > t->Number(1, "ssim_srgb"),
             flip = t->Number(0, "flip") < t->Number(1, "flip");
        lines.push_back(fmt::format(
            "Figure 5: importance-sampled channels beat the even split: SSIM {:.3f} vs {:.3f} ({}), "
            "FLIP {:.3f} vs {:.3f} ({})",
            t->Number(0, "ssim_srgb"), t->Number(1, "ssim_srgb"), Yes(ssim), t->Number(0, "flip"),
            t->Number(1, "flip"), Yes(flip)));
        bool ssimDof = t->Number(0, "ssim_srgb_defocus") > t->Number(1, "ssim_srgb_defocus"),
             flipDof = t->Number(0, "flip_defocus") < t->Number(1, "flip_defocus");
        lines.push_back(
            fmt::format("Figure 5 against the defocus-aware reference: SSIM {:.3f} vs {:.3f} ({}), FLIP "
                        "{:.3f} vs {:.3f} ({})",
                        t->Number(0, "ssim_srgb_defocus"), t->Number(1, "ssim_srgb_defocus"), Yes(ssimDof),
                        t->Number(0, "flip_defocus"), t->Number(1, "flip_defocus"), Yes(flipDof)));
    }
    if (const ResultTable* t = results.Find("fig6")) {
        double g[3] = {NAN, NAN, NAN}, r[3] = {NAN, NAN, NAN};
        int geometric = 0, views = 0;
        for (std::size_t k = 0; k < t->Rows(); ++k) {
            if (t->Text(k, "side") != "mean") {
                ++views;
                geometric += t->Number(k, "corr_geometric") > t->Number(k, "corr_mirrored");
                continue;
            }
            double* v = t->Text(k, "method") == "raycast" ? r : g;
            v[0] = t->Number(k, "region_psnr_srgb"), v[1] = t->Number(k, "region_flip"),
            v[2] = t->Number(k, "region_brightness");
        }
        lines.push_back(fmt::format(
            "Figure 6: raycast beats gbuffer in the off-axis-only region: PSNR {:.2f} vs {:.2f} dB ({}), "
            "FLIP {:.3f} vs {:.3f} ({}), brightness {:.2f} vs {:.2f} of the reference ({}); the views "
            "follow the parallax of geometric optics in {} of {} ({})",
            r[0], g[0], Yes(r[0] > g[0]), r[1], g[1], Yes(r[1] < g[1]), r[2], g[2],
            Yes(std::abs(1.0 - r[2]) < std::abs(1.0 - g[2])), geometric, views, Yes(geometric == views)));
    }
    if (const ResultTable* t = results.Find("table4"); t && t->Rows() > 1) {
        std::size_t last = t->Rows() - 1;  // raycast
        double bestPsnr = -1e9, bestFlip = 1e9, fastest = 1e9;
        for (std::size_t k = 0; k < last; ++k) {
            bestPsnr = std::max(bestPsnr, t->Number(k, "psnr_srgb"));
            bestFlip = std::min(bestFlip, t->Number(k, "flip"));
            fastest = std::min(fastest, t->Number(k, "scatter_ms"));
        }
        lines.push_back(fmt::format(
            "Table 4: raycast against the best viewports:K: PSNR {:.2f} vs {:.2f} ({}), FLIP {:.3f} vs "
            "{:.3f} ({}), scattering {:.2f} ms vs the fastest {:.2f} ms ({})",
            t->Number(last, "psnr_srgb"), bestPsnr, Yes(t->Number(last, "psnr_srgb") > bestPsnr),
            t->Number(last, "flip"), bestFlip, Yes(t->Number(last, "flip") < bestFlip),
            t->Number(last, "scatter_ms"), fastest, Yes(t->Number(last, "scatter_ms") < fastest)));
    }
    if (const ResultTable* t = results.Find("table3"); t && t->Rows() > 1) {
        std::size_t last = t->Rows() - 1;
        lines.push_back(fmt::format(
            "Table 3: splatting time falls with the radius: {:.1f} ms at {} to {:.1f} ms at {} ({}); SSIM "
            "{:.3f} to {:.3f}",
            t->Number(0, "splat_ms"), t->Text(0, "radius"), t->Number(last, "splat_ms"),
            t->Text(last, "radius"), Yes(t->Number(last, "splat_ms") < t->Number(0, "splat_ms")),
            t->Number(0, "ssim_srgb"), t->Number(last, "ssim_srgb")));
    }
    return lines;
}

}  // namespace

void WriteEvalOutputs(const EvalResults& results, const std::string& outDir, const std::string& command,
                      bool havePlots) {
    const fs::path dir(outDir);
    for (const ResultTable& t : results.tables) WriteTableFiles(t, (dir / "tables").string());
    Json json = results.json;
    json["command"] = command;
    json["trends"] = Json::MakeArray();
    for (const std::string& line : TrendChecks(results)) json["trends"].Push(line);
    WriteFileAtomically((dir / "eval.json").string(), [&](AtomicFile& f) { f.Write(json.Dump() + "\n"); });

    MachineInfo machine = DescribeMachine();
    std::time_t now = std::time(nullptr);
    char date[32];
    std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&now));
    std::string md;
    md += "# holo: the paper's experiments in simulation\n\n";
    md += fmt::format("Generated by `{}` on {}, on {} ({} threads, SIMD {}); {:.0f} s.\n\n", command, date,
                      machine.cpu, machine.cores, ActiveSimdTarget(), results.seconds);
    md += "Setup: " + results.setupText + "\n\n";
    md +=
        "**Every number here is simulated**: holograms rendered by holo, reconstructed by its viewer "
        "simulator "
        "(band-limited angular spectrum propagation of the 8-bit phase maps, intensities averaged over the "
        "n_h "
        "frames) and scored against the pinhole render of the scene and against the defocus-aware reference "
        "(the 'dof' columns: what an eye focused where the reconstruction is sees through its pupil, so that "
        "correct defocus is not counted as error). The paper's numbers, shown beside ours, "
        "are "
        "optical captures (HoloEye Luna, 520 nm laser, camera) scored with PSNR, SSIM and LPIPS; its times "
        "come from "
        "an RTX 4090. Absolute values are not comparable (speckle, optics, the camera, the references "
        "differ); the "
        "trends are what should agree.\n\n";
    md += "## Trends\n\n";
    for (const std::string& line : TrendChecks(results)) md += "- " + line + "\n";
    md += "\n";
    for (const ResultTable& t : results.tables) {
        md += "## " + t.Title() + "\n\n" + t.Markdown() + "\n";
    }
    if (havePlots) {
        md += "## Plots\n\n";
        for (const char* plot : {"quality_vs_points", "quality_vs_time", "convergence", "radius"})
            if (fs::exists(dir / "plots" / (std::string(plot) + ".png")))
                md += fmt::format("![{0}](plots/{0}.png)\n\n", plot);
        md += "## Image grids\n\n";
        if (const Json* figures = results.json.Find("figures")) (void)figures;
        for (auto& entry : fs::directory_iterator(dir / "figures"))
            if (entry.path().extension() == ".png")
                md += fmt::format("![{0}](figures/{0}.png)\n\n", entry.path().stem().string());
    } else {
        md +=
            "No plots: python3 with matplotlib was not found (scripts/install-deps.sh installs "
            "python3-matplotlib); "
            "the tables and images/ are complete without it.\n";
    }
    WriteFileAtomically((dir / "report.md").string(), [&](AtomicFile& f) { f.Write(md); });
}

}  // namespace holo
