// PLY (Stanford polygon format) point clouds: a reader for ascii, binary_little_endian and
// binary_big_endian files with any scalar property types (list properties and other
// elements, e.g. faces, are skipped), and a writer of named columns. holo's own point files
// (hologram-space points, scene points) are described in docs/formats.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace holo {

enum class PlyFormat { Ascii, BinaryLittleEndian, BinaryBigEndian };
enum class PlyType { Int8, Uint8, Int16, Uint16, Int32, Uint32, Float32, Float64 };

const char* PlyTypeName(PlyType type);  // "char", "uchar", ..., "float", "double"

struct PlyProperty {
    std::string name;
    PlyType type = PlyType::Float32;  // for a list: the item type
    bool isList = false;
    PlyType countType = PlyType::Uint8;  // lists only
};

struct PlyElement {
    std::string name;
    uint64_t count = 0;
    std::vector<PlyProperty> properties;
};

struct PlyHeader {
    PlyFormat format = PlyFormat::BinaryLittleEndian;
    std::vector<PlyElement> elements;
    std::vector<std::string> comments;
    std::size_t dataOffset = 0;  // bytes from the start of the file to the first element's data
};

// Scalar properties of one element, each converted to double (exact for every PLY type).
struct PlyColumns {
    std::string source;   // the file, for messages
    std::string element;  // "vertex"
    std::size_t count = 0;
    std::vector<std::string> names;
    std::vector<PlyType> types;
    std::vector<std::vector<double>> values;  // values[k][item] for names[k]

    int Find(std::string_view name) const;  // index into names, -1 when absent
    // Throws InputError "FILE: element 'vertex' has no property 'NAME'".
    const std::vector<double>& Column(std::string_view name) const;
    PlyType Type(std::string_view name) const;
};

// Parses the header only. Throws InputError naming the file and header line.
PlyHeader ReadPlyHeader(const std::string& path);

// The guard in front of assimp's PLY importer, which hangs on a header that never ends,
// crashes on a NUL byte in an ascii file and allocates what a header claims: checks that the
// header parses and ends within 1 MiB, that an ascii file holds no NUL byte, and that every
// element's declared count fits in the bytes after the header (each ascii value takes at least
// two bytes, each binary item at least its scalar and list-count sizes), and that the body
// reads with holo's own reader (values parse as their types, list lengths fit their count
// types and the file). Throws InputError naming the file and the element.
void CheckPlyForImport(const std::string& path);

// Reads the given scalar properties (all scalar properties when `properties` is empty) of
// `element`. A property not in the header, an element not in the file, a truncated body, a
// malformed number or a list whose length runs past the data: InputError naming the file,
// the element, the item index and the property.
PlyColumns ReadPlyElement(const std::string& path, std::string_view element = "vertex",
                          std::span<const std::string> properties = {});

// Writes one element ("vertex" by default) of named columns. The spans are read in Write()
// and must live until then; all columns have the same length.
class PlyWriter {
  public:
    explicit PlyWriter(std::size_t count, std::string element = "vertex");

    PlyWriter& Comment(std::string text);
    PlyWriter& Int8(std::string name, std::span<const int8_t> values);
    PlyWriter& Uchar(std::string name, std::span<const uint8_t> values);
    PlyWriter& Int16(std::string name, std::span<const int16_t> values);
    PlyWriter& Uint16(std::string name, std::span<const uint16_t> values);
    PlyWriter& Int(std::string name, std::span<const int32_t> values);
    PlyWriter& Uint(std::string name, std::span<const uint32_t> values);
    PlyWriter& Float(std::string name, std::span<const float> values);
    PlyWriter& Double(std::string name, std::span<const double> values);

    // Atomic (io/file.h); binary little-endian unless asked otherwise. Throws InputError
    // naming the file when it cannot be written.
    void Write(const std::string& path, PlyFormat format = PlyFormat::BinaryLittleEndian) const;

  private:
    struct Column {
        std::string name;
        PlyType type;
        const void* data;
    };
    PlyWriter& Add(std::string name, PlyType type, const void* data, std::size_t size);

    std::size_t count_;
    std::string element_;
    std::vector<std::string> comments_;
    std::vector<Column> columns_;
};

}  // namespace holo
