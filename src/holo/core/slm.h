// The spatial light modulator: resolution, pixel pitch, the three laser wavelengths, and the
// optics that follow from them (DESIGN.md "Units and coordinates", "The optics in formulas").
#pragma once

#include <array>
#include <cmath>
#include <functional>
#include <string>
#include <string_view>

namespace holo {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
constexpr int kChannels = 3;  // r, g, b

struct SlmSpec {
    int width = 1920;
    int height = 1080;
    double pitch = 4.5e-6;                                    // metres
    std::array<double, kChannels> wavelengths{638e-9, 520e-9, 450e-9};  // metres, r g b

    // Grating equation (Eq. 1): sin(theta_max) = lambda / (2 p).
    double SinThetaMax(int channel) const { return wavelengths[channel] / (2.0 * pitch); }
    double ThetaMax(int channel) const { return std::asin(SinThetaMax(channel)); }
    double TanThetaMax(int channel) const { return std::tan(ThetaMax(channel)); }
    double WaveNumber(int channel) const { return kTwoPi / wavelengths[channel]; }

    // Pixel centres (DESIGN.md): x = (i - (W-1)/2) p, y = ((H-1)/2 - j) p.
    double PixelX(double i) const { return (i - 0.5 * (width - 1)) * pitch; }
    double PixelY(double j) const { return (0.5 * (height - 1) - j) * pitch; }
    double ColumnOf(double x) const { return x / pitch + 0.5 * (width - 1); }
    double RowOf(double y) const { return 0.5 * (height - 1) - y / pitch; }

    double WidthMetres() const { return width * pitch; }
    double HeightMetres() const { return height * pitch; }

    // Throws InputError naming the field when a value is impossible (non-positive size or
    // pitch, lambda <= 0, lambda >= 2p). `where(key)` names the source of a key (a file, or
    // "--set") for the message.
    void Validate(const std::function<std::string(std::string_view key)>& where) const;
    void Validate(std::string_view where = "slm") const {
        Validate([where](std::string_view) { return std::string(where); });
    }
};

// Presets by name; throws InputError for an unknown name. Known: "holoeye-luna".
SlmSpec SlmPreset(std::string_view name);

inline const char* ChannelName(int channel) {
    static const char* names[kChannels] = {"r", "g", "b"};
    return names[channel];
}

}  // namespace holo
