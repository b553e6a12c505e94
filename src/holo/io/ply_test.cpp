#include "holo/io/ply.h"

#include <gtest/gtest.h>

#include <cstring>

#include "holo/io/hologram_ply.h"
#include "holo/io/test_support.h"

namespace holo {
namespace {

using testing::ExpectInputError;
using testing::ScopedTempDir;

template <typename T>
void Put(std::vector<uint8_t>& bytes, T value, bool bigEndian = false) {
    uint8_t raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof(T));
    if (bigEndian) std::reverse(raw, raw + sizeof(T));
    bytes.insert(bytes.end(), raw, raw + sizeof(T));
}

std::vector<uint8_t> Text(const std::string& s) { return std::vector<uint8_t>(s.begin(), s.end()); }

TEST(Ply, RoundTripAllFormatsAndTypes) {
    ScopedTempDir dir;
    const std::size_t n = 5000;  // more than one write chunk
    std::vector<float> f(n);
    std::vector<double> d(n);
    std::vector<uint8_t> u8(n);
    std::vector<int32_t> i32(n);
    std::vector<uint16_t> u16(n);
    std::vector<int8_t> i8(n);
    testing::Lcg lcg(3);
    for (std::size_t k = 0; k < n; ++k) {
        f[k] = float(lcg.Uniform() * 2e-3 - 1e-3);
        d[k] = 0.01 - lcg.Uniform() * 0.009 + 1e-17 * double(k);
        u8[k] = uint8_t(k % 3);
        i32[k] = int32_t(k) * 7919 - 1000000;
        u16[k] = uint16_t(k * 13);
        i8[k] = int8_t(int(k % 256) - 128);
    }
    for (PlyFormat format : {PlyFormat::BinaryLittleEndian, PlyFormat::BinaryBigEndian, PlyFormat::Ascii}) {
        std::string path = dir.File("cloud.ply");
        PlyWriter(n)
            .Comment("test cloud")
            .Float("x", f)
            .Double("z", d)
            .Uchar("channel", u8)
            .Int("id", i32)
            .Uint16("w", u16)
            .Int8("s", i8)
            .Write(path, format);
        PlyHeader header = ReadPlyHeader(path);
        EXPECT_EQ(header.format, format);
        ASSERT_EQ(header.elements.size(), 1u);
        EXPECT_EQ(header.elements[0].count, n);
        EXPECT_EQ(header.comments, std::vector<std::string>{"test cloud"});
        PlyColumns all = ReadPlyElement(path);
        EXPECT_EQ(all.names, (std::vector<std::string>{"x", "z", "channel", "id", "w", "s"}));
        EXPECT_EQ(all.Type("z"), PlyType::Float64);
        EXPECT_EQ(all.Type("x"), PlyType::Float32);
        for (std::size_t k = 0; k < n; ++k) {
            ASSERT_EQ(all.Column("x")[k], double(f[k])) << k;  // exact, ascii included
            ASSERT_EQ(all.Column("z")[k], d[k]) << k;
            ASSERT_EQ(all.Column("channel")[k], u8[k]);
            ASSERT_EQ(all.Column("id")[k], i32[k]);
            ASSERT_EQ(all.Column("w")[k], u16[k]);
            ASSERT_EQ(all.Column("s")[k], i8[k]);
        }
        const std::string some[] = {"id", "x"};
        PlyColumns two = ReadPlyElement(path, "vertex", some);
        EXPECT_EQ(two.names, (std::vector<std::string>{"id", "x"}));
        EXPECT_EQ(two.Column("id")[4999], i32[4999]);
    }
    EXPECT_EQ(dir.Entries(), std::vector<std::string>{"cloud.ply"});
}

// Files laid out byte by byte here, as another tool writes them: an element with a list
// before the vertices, faces after them, doubles and ints mixed.
TEST(Ply, SkipsOtherElementsAndListsBinaryAndAscii) {
    ScopedTempDir dir;
    for (bool bigEndian : {false, true}) {
        std::string header = std::string("ply\nformat ") +
                             (bigEndian ? "binary_big_endian" : "binary_little_endian") +
                             " 1.0\ncomment made by hand\nelement camera 2\nproperty list uchar int tags\n"
                             "property float fov\nelement vertex 3\nproperty double x\nproperty float y\n"
                             "property int z\nproperty list int uchar extra\nelement face 1\n"
                             "property list uchar int vertex_indices\nend_header\n";
        std::vector<uint8_t> bytes = Text(header);
        // camera 0: 2 tags; camera 1: 0 tags.
        Put<uint8_t>(bytes, 2), Put<int32_t>(bytes, 7, bigEndian), Put<int32_t>(bytes, 8, bigEndian),
            Put<float>(bytes, 1.5f, bigEndian);
        Put<uint8_t>(bytes, 0), Put<float>(bytes, 2.5f, bigEndian);
        for (int v = 0; v < 3; ++v) {
            Put<double>(bytes, 0.1 * v + 1e-12, bigEndian);
            Put<float>(bytes, -float(v), bigEndian);
            Put<int32_t>(bytes, 100 + v, bigEndian);
            Put<int32_t>(bytes, v, bigEndian);  // list length v
            for (int e = 0; e < v; ++e) Put<uint8_t>(bytes, uint8_t(e));
        }
        Put<uint8_t>(bytes, 3), Put<int32_t>(bytes, 0, bigEndian), Put<int32_t>(bytes, 1, bigEndian),
            Put<int32_t>(bytes, 2, bigEndian);
        std::string path = dir.File("hand.ply");
        testing::WriteBytes(path, bytes);
        PlyColumns vertex = ReadPlyElement(path);
        EXPECT_EQ(vertex.names, (std::vector<std::string>{"x", "y", "z"}));
        ASSERT_EQ(vertex.count, 3u);
        EXPECT_EQ(vertex.Column("x")[2], 0.2 + 1e-12);
        EXPECT_EQ(vertex.Column("y")[1], -1.0);
        EXPECT_EQ(vertex.Column("z")[2], 102.0);
        PlyColumns camera = ReadPlyElement(path, "camera");
        EXPECT_EQ(camera.Column("fov")[1], 2.5);
    }
    std::string ascii =
        "ply\r\nformat ascii 1.0\r\nelement face 2\r\nproperty list uchar int vertex_indices\r\n"
        "element vertex 2\r\nproperty float x\r\nproperty uchar channel\r\nproperty double "
        "phase\r\nend_header\r\n"
        "3 0 1 2\r\n4 0 1 2 3\r\n1.5e-3 2 -3.25\r\n+0.5   0\t6.25\r\n";
    std::string path = dir.File("ascii.ply");
    testing::WriteText(path, ascii);
    PlyColumns vertex = ReadPlyElement(path);
    EXPECT_EQ(vertex.Column("x"), (std::vector<double>{double(1.5e-3f), 0.5}));
    EXPECT_EQ(vertex.Column("channel"), (std::vector<double>{2, 0}));
    EXPECT_EQ(vertex.Column("phase"), (std::vector<double>{-3.25, 6.25}));
}

TEST(Ply, HologramPointsRoundTripAndDepthConvention) {
    ScopedTempDir dir;
    const double wrpDistance = 0.01;
    HologramPoints points;
    points.push_back(1e-4, -2e-4, 0.0, 1.0f, 0.0f, 0);
    points.push_back(-3e-3, 2e-3, 0.003, 0.5f, 3.0f, 1);
    points.push_back(4.5e-6, 0.0, 0.009, 2.0f, -1.0f, 2);
    for (PlyFormat format : {PlyFormat::BinaryLittleEndian, PlyFormat::Ascii}) {
        std::string path = dir.File("points.ply");
        WriteHologramPly(path, points, wrpDistance, format);
        // On disk, z = z_w - d': the point 3 mm behind the WRP sits at z = 7 mm.
        PlyColumns raw = ReadPlyElement(path);
        EXPECT_EQ(raw.Type("z"), PlyType::Float64);
        EXPECT_DOUBLE_EQ(raw.Column("z")[1], 0.007);
        EXPECT_DOUBLE_EQ(raw.Column("z")[0], 0.01);
        HologramPoints back = ReadHologramPly(path, wrpDistance);
        ASSERT_EQ(back.size(), 3u);
        for (std::size_t i = 0; i < 3; ++i) {
            EXPECT_EQ(back.x[i], points.x[i]);
            EXPECT_EQ(back.y[i], points.y[i]);
            EXPECT_NEAR(back.depth[i], points.depth[i], 1e-17);
            EXPECT_EQ(back.amplitude[i], points.amplitude[i]);
            EXPECT_EQ(back.phase[i], points.phase[i]);
            EXPECT_EQ(back.channel[i], points.channel[i]);
        }
    }
    // Another writer's file: float positions, int channel, double phase, extra properties.
    std::string path = dir.File("float.ply");
    testing::WriteText(
        path,
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nproperty float nx\nproperty double phase\nproperty float amplitude\n"
        "property int channel\nend_header\n"
        "0 0 0.01 1 0.5 1 1\n1e-3 -1e-3 0.0055 0 6.0 0.25 2\n0 0 0.0100000007 0 0 1 0\n");
    HologramPoints cloud = ReadHologramPly(path, wrpDistance);
    ASSERT_EQ(cloud.size(), 3u);
    EXPECT_NEAR(cloud.depth[0], 0.0, 1e-9);  // float(0.01) = 0.01 - 2.2e-10
    EXPECT_EQ(cloud.depth[2], 0.0);  // float z = 0.01 + 7.1e-10, within float rounding of the WRP: clamped
    EXPECT_NEAR(cloud.depth[1], 0.0045, 1e-9);
    EXPECT_EQ(cloud.channel[1], 2);
    EXPECT_FLOAT_EQ(cloud.phase[1], 6.0f);
}

TEST(Ply, BadInputNamesFileAndProperty) {
    ScopedTempDir dir;
    auto file = [&](const std::string& name, const std::string& text) {
        std::string path = dir.File(name);
        testing::WriteText(path, text);
        return path;
    };
    std::string missing = dir.File("missing.ply");
    ExpectInputError([&] { ReadHologramPly(missing, 0.01); }, {missing, "no such file"});
    std::string magic = file("magic.ply", "PLY\nformat ascii 1.0\nend_header\n");
    ExpectInputError([&] { ReadPlyElement(magic); }, {magic, "not a PLY"});
    std::string noEnd = file("noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n");
    ExpectInputError([&] { ReadPlyElement(noEnd); }, {noEnd, "end_header"});
    std::string badType =
        file("type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\nend_header\n1\n");
    ExpectInputError([&] { ReadPlyElement(badType); }, {badType, "line 4", "half"});
    std::string badFormat = file("fmt.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n");
    ExpectInputError([&] { ReadPlyElement(badFormat); }, {badFormat, "unknown format"});
    std::string noVertex = file("novertex.ply", "ply\nformat ascii 1.0\nelement face 0\nend_header\n");
    ExpectInputError([&] { ReadPlyElement(noVertex); }, {noVertex, "no element 'vertex'"});

    const std::string full =
        "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
        "property float z\nproperty float phase\nproperty uchar channel\n";
    std::string noAmplitude = file("noamp.ply", full + "end_header\n0 0 0 0 1\n");
    ExpectInputError([&] { ReadHologramPly(noAmplitude, 0.01); }, {noAmplitude, "'amplitude'"});
    std::string badNumber = file("num.ply", full + "property float amplitude\nend_header\n0 0 abc 0 1 1\n");
    ExpectInputError([&] { ReadHologramPly(badNumber, 0.01); }, {badNumber, "item 0", "'z'", "abc"});
    std::string badChannel = file("chan.ply", full + "property float amplitude\nend_header\n0 0 0 0 3 1\n");
    ExpectInputError([&] { ReadHologramPly(badChannel, 0.01); }, {badChannel, "vertex 0", "'channel'"});
    std::string front = file("front.ply", full + "property float amplitude\nend_header\n0 0 0.02 0 1 1\n");
    ExpectInputError([&] { ReadHologramPly(front, 0.01); },
                     {front, "vertex 0", "'z'", "in front of the WRP"});
    std::string negative = file("neg.ply", full + "property float amplitude\nend_header\n0 0 0 0 1 -1\n");
    ExpectInputError([&] { ReadHologramPly(negative, 0.01); }, {negative, "'amplitude'"});
    std::string nan = file("nan.ply", full + "property float amplitude\nend_header\nnan 0 0 0 1 1\n");
    ExpectInputError([&] { ReadHologramPly(nan, 0.01); }, {nan, "'x'", "not finite"});
    std::string shortAscii = file("short.ply", full + "property float amplitude\nend_header\n0 0 0 0 1\n");
    ExpectInputError([&] { ReadHologramPly(shortAscii, 0.01); }, {shortAscii, "truncated"});
    std::string huge =
        file("huge.ply",
             "ply\nformat ascii 1.0\nelement vertex 18446744073709551615\nproperty float x\nend_header\n1\n");
    ExpectInputError([&] { ReadPlyElement(huge); }, {huge, "truncated"});
    std::string overflowCount =
        file("ovf.ply", "ply\nformat ascii 1.0\nelement vertex 99999999999999999999999\nend_header\n");
    ExpectInputError([&] { ReadPlyElement(overflowCount); }, {overflowCount, "malformed element"});
    // An element without properties and a count of 4e18 was walked item by item for ever (found
    // by fuzz/ply_points.cpp; in its corpus): it holds no data and is skipped. A second format
    // line or a second element of a name is refused.
    const std::string pointless = "ply\nformat ascii 1.0\nelement junk 4222222222222222222\nelement vertex 1\n"
                                  "property float x\nend_header\n1\n";
    for (PlyFormat format : {PlyFormat::Ascii, PlyFormat::BinaryLittleEndian}) {
        std::string text = pointless;
        std::vector<uint8_t> bytes;
        if (format == PlyFormat::BinaryLittleEndian) {
            text.replace(text.find("ascii"), 5, "binary_little_endian");
            text.resize(text.size() - 2);
            bytes = Text(text);
            Put<float>(bytes, 1.0f);
        } else {
            bytes = Text(text);
        }
        std::string path = dir.File("pointless.ply");
        testing::WriteBytes(path, bytes);
        const PlyColumns columns = ReadPlyElement(path);
        ASSERT_EQ(columns.count, 1u);
        EXPECT_EQ(columns.values[0][0], 1.0);
    }
    std::string twoFormats = file("fmt2.ply", "ply\nformat ascii 1.0\nformat ascii 1.0\nend_header\n");
    ExpectInputError([&] { ReadPlyElement(twoFormats); }, {twoFormats, "line 3", "second format"});
    std::string twoVertex = file("vert2.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                                              "element vertex 1\nproperty float y\nend_header\n1\n2\n");
    ExpectInputError([&] { ReadPlyElement(twoVertex); }, {twoVertex, "line 5", "duplicate element"});

    // Binary: a truncated body at every length, a list running past the end, a hostile count.
    HologramPoints points;
    for (int k = 0; k < 4; ++k) points.push_back(k * 1e-5, 0, 1e-3 * k, 1, 0, uint8_t(k % 3));
    std::string good = dir.File("good.ply");
    WriteHologramPly(good, points, 0.01);
    auto bytes = testing::ReadBytes(good);
    std::size_t headerSize = ReadPlyHeader(good).dataOffset;
    for (std::size_t keep = headerSize; keep < bytes.size(); keep += 5) {
        std::string cut = dir.File("cut.ply");
        testing::WriteBytes(cut, std::vector<uint8_t>(bytes.begin(), bytes.begin() + keep));
        ExpectInputError([&] { ReadHologramPly(cut, 0.01); }, {cut, "truncated"});
    }
    std::vector<uint8_t> list = Text(
        "ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list uint int v\n"
        "element vertex 0\nproperty float x\nend_header\n");
    Put<uint32_t>(list, 4000000000u), Put<int32_t>(list, 1);
    std::string longList = dir.File("list.ply");
    testing::WriteBytes(longList, list);
    ExpectInputError([&] { ReadPlyElement(longList); }, {longList, "truncated", "'face'"});
    std::vector<uint8_t> many = Text(
        "ply\nformat binary_little_endian 1.0\nelement vertex 4611686018427387904\n"
        "property float x\nend_header\n");
    Put<float>(many, 1.0f);
    std::string hostile = dir.File("many.ply");
    testing::WriteBytes(hostile, many);
    ExpectInputError([&] { ReadPlyElement(hostile); }, {hostile, "truncated"});
}

TEST(Ply, FailedWriteLeavesNoFile) {
    ScopedTempDir dir;
    std::string path = dir.File("nodir/points.ply");
    HologramPoints points;
    points.push_back(0, 0, 0, 1, 0, 0);
    ExpectInputError([&] { WriteHologramPly(path, points, 0.01); }, {path});
    EXPECT_TRUE(dir.Entries().empty());
}

}  // namespace
}  // namespace holo
