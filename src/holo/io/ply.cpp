#include "holo/io/ply.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>

#include "holo/io/file.h"
#include "holo/util/error.h"

namespace holo {
namespace {

constexpr std::size_t kMaxHeaderBytes = std::size_t(1) << 20;
constexpr std::size_t kMaxProperties = 1024;

struct TypeInfo {
    PlyType type;
    const char* name;
    const char* alias;
    std::size_t size;
    bool isInteger;
    double min, max;
};

constexpr TypeInfo kTypes[] = {
    {PlyType::Int8, "char", "int8", 1, true, -128.0, 127.0},
    {PlyType::Uint8, "uchar", "uint8", 1, true, 0.0, 255.0},
    {PlyType::Int16, "short", "int16", 2, true, -32768.0, 32767.0},
    {PlyType::Uint16, "ushort", "uint16", 2, true, 0.0, 65535.0},
    {PlyType::Int32, "int", "int32", 4, true, -2147483648.0, 2147483647.0},
    {PlyType::Uint32, "uint", "uint32", 4, true, 0.0, 4294967295.0},
    {PlyType::Float32, "float", "float32", 4, false, 0.0, 0.0},
    {PlyType::Float64, "double", "float64", 8, false, 0.0, 0.0},
};

const TypeInfo& Info(PlyType type) { return kTypes[int(type)]; }

bool ParseType(std::string_view word, PlyType& type) {
    for (const TypeInfo& info : kTypes)
        if (word == info.name || word == info.alias) return type = info.type, true;
    return false;
}

std::vector<std::string_view> Words(std::string_view line) {
    std::vector<std::string_view> words;
    std::size_t pos = 0;
    while (pos < line.size()) {
        while (pos < line.size() && (line[pos] == ' ' || line[pos] == '\t' || line[pos] == '\r')) ++pos;
        std::size_t start = pos;
        while (pos < line.size() && line[pos] != ' ' && line[pos] != '\t' && line[pos] != '\r') ++pos;
        if (pos > start) words.push_back(line.substr(start, pos - start));
    }
    return words;
}

bool ParseCount(std::string_view word, uint64_t& value) {
    auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), value);
    return ec == std::errc() && end == word.data() + word.size();
}

PlyHeader ParseHeader(const std::string& path, const std::vector<uint8_t>& bytes) {
    std::string_view text(reinterpret_cast<const char*>(bytes.data()),
                          std::min(bytes.size(), kMaxHeaderBytes));
    if (text.substr(0, 4) != "ply\n" && text.substr(0, 5) != "ply\r\n")
        ThrowInput("{}: not a PLY file (bad magic)", path);
    PlyHeader header;
    bool haveFormat = false;
    std::size_t pos = 0;
    for (int line = 1;; ++line) {
        std::size_t end = text.find('\n', pos);
        if (end == std::string_view::npos)
            ThrowInput("{}: PLY header has no end_header{}", path,
                       bytes.size() > kMaxHeaderBytes ? " in its first 1 MiB" : " (truncated file?)");
        std::string_view current = text.substr(pos, end - pos);
        pos = end + 1;
        auto words = Words(current);
        if (line == 1) continue;  // "ply"
        if (words.empty()) continue;
        std::string_view keyword = words[0];
        auto bad = [&](std::string_view what) {
            ThrowInput("{}: line {}: {} in PLY header: '{}'", path, line, what, Printable(current));
        };
        if (keyword == "format") {
            if (haveFormat) bad("second format line");
            if (words.size() != 3) bad("malformed format line");
            if (words[1] == "ascii")
                header.format = PlyFormat::Ascii;
            else if (words[1] == "binary_little_endian")
                header.format = PlyFormat::BinaryLittleEndian;
            else if (words[1] == "binary_big_endian")
                header.format = PlyFormat::BinaryBigEndian;
            else
                bad("unknown format");
            if (words[2] != "1.0") bad("unsupported version");
            haveFormat = true;
        } else if (keyword == "comment" || keyword == "obj_info") {
            std::size_t start = current.find(keyword) + keyword.size();
            std::string_view rest = current.substr(std::min(current.size(), start + 1));
            if (!rest.empty() && rest.back() == '\r') rest.remove_suffix(1);
            header.comments.emplace_back(rest);
        } else if (keyword == "element") {
            PlyElement element;
            if (words.size() != 3 || !ParseCount(words[2], element.count)) bad("malformed element line");
            element.name = std::string(words[1]);
            // A second element of a name: readers would take the first, the writer meant either.
            for (const PlyElement& e : header.elements)
                if (e.name == element.name) bad("duplicate element");
            header.elements.push_back(std::move(element));
        } else if (keyword == "property") {
            if (header.elements.empty()) bad("property before any element");
            PlyProperty property;
            if (words.size() == 3) {
                if (!ParseType(words[1], property.type)) bad("unknown property type");
                property.name = std::string(words[2]);
            } else if (words.size() == 5 && words[1] == "list") {
                property.isList = true;
                if (!ParseType(words[2], property.countType) || !Info(property.countType).isInteger)
                    bad("bad list count type");
                if (!ParseType(words[3], property.type)) bad("unknown property type");
                property.name = std::string(words[4]);
            } else {
                bad("malformed property line");
            }
            auto& properties = header.elements.back().properties;
            for (const PlyProperty& p : properties)
                if (p.name == property.name) bad("duplicate property");
            if (properties.size() >= kMaxProperties) bad("too many properties");
            properties.push_back(std::move(property));
        } else if (keyword == "end_header") {
            if (!haveFormat) ThrowInput("{}: PLY header has no format line", path);
            header.dataOffset = pos;
            return header;
        } else {
            bad("unknown keyword");
        }
    }
}

// Binary decoding of one value at `p` (bounds already checked).
double Decode(const uint8_t* p, PlyType type, bool swap) {
    uint8_t raw[8];
    const std::size_t size = Info(type).size;
    std::memcpy(raw, p, size);
    if (swap) std::reverse(raw, raw + size);
    switch (type) {
        case PlyType::Int8:
            return double(int8_t(raw[0]));
        case PlyType::Uint8:
            return double(raw[0]);
        case PlyType::Int16: {
            int16_t v;
            std::memcpy(&v, raw, 2);
            return v;
        }
        case PlyType::Uint16: {
            uint16_t v;
            std::memcpy(&v, raw, 2);
            return v;
        }
        case PlyType::Int32: {
            int32_t v;
            std::memcpy(&v, raw, 4);
            return v;
        }
        case PlyType::Uint32: {
            uint32_t v;
            std::memcpy(&v, raw, 4);
            return v;
        }
        case PlyType::Float32: {
            float v;
            std::memcpy(&v, raw, 4);
            return v;
        }
        case PlyType::Float64: {
            double v;
            std::memcpy(&v, raw, 8);
            return v;
        }
    }
    return 0.0;
}

// Walks the body element by element; calls `store(slot, item, value)` for the properties of
// the target element that have a slot (>= 0).
class BodyReader {
  public:
    BodyReader(const std::string& path, const std::vector<uint8_t>& bytes, const PlyHeader& header)
        : path_(path), bytes_(bytes), header_(header), pos_(header.dataOffset) {}

    template <typename Store>
    void Read(std::size_t target, const std::vector<int>& slots, Store&& store) {
        for (std::size_t e = 0; e <= target; ++e) {
            const PlyElement& element = header_.elements[e];
            const bool wanted = e == target;
            if (header_.format == PlyFormat::Ascii)
                ReadAscii(element, wanted ? &slots : nullptr, store);
            else
                ReadBinary(element, wanted ? &slots : nullptr, store);
        }
    }

  private:
    [[noreturn]] void Truncated(const PlyElement& element, uint64_t item) const {
        ThrowInput("{}: PLY data truncated in element '{}' item {} of {}", path_, element.name, item,
                   element.count);
    }

    template <typename Store>
    void ReadBinary(const PlyElement& element, const std::vector<int>* slots, Store& store) {
        const bool swap =
            (header_.format == PlyFormat::BinaryBigEndian) != (std::endian::native == std::endian::big);
        bool hasList = false;
        std::size_t rowSize = 0;
        for (const PlyProperty& p : element.properties) {
            hasList |= p.isList;
            rowSize += p.isList ? 0 : Info(p.type).size;
        }
        const std::size_t remaining = bytes_.size() - pos_;
        if (element.properties.empty()) return;  // no data, whatever the count (as ReadAscii)
        if (!hasList) {
            // Fixed-size rows: one bounds check for the whole element.
            if (rowSize > 0 && element.count > remaining / rowSize) Truncated(element, remaining / rowSize);
            if (slots) {
                std::vector<std::size_t> offsets;
                std::size_t offset = 0;
                for (const PlyProperty& p : element.properties)
                    offsets.push_back(offset), offset += Info(p.type).size;
                for (uint64_t item = 0; item < element.count; ++item) {
                    const uint8_t* row = bytes_.data() + pos_ + item * rowSize;
                    for (std::size_t k = 0; k < element.properties.size(); ++k)
                        if ((*slots)[k] >= 0)
                            store((*slots)[k], item,
                                  Decode(row + offsets[k], element.properties[k].type, swap));
                }
            }
            pos_ += std::size_t(element.count) * rowSize;
            return;
        }
        // Variable-size rows: the smallest row (empty lists) bounds the count before any
        // allocation depends on it.
        std::size_t minRow = 0;
        for (const PlyProperty& p : element.properties) minRow += Info(p.isList ? p.countType : p.type).size;
        if (element.count > remaining / minRow) Truncated(element, remaining / minRow);
        for (uint64_t item = 0; item < element.count; ++item) {
            for (std::size_t k = 0; k < element.properties.size(); ++k) {
                const PlyProperty& p = element.properties[k];
                if (!p.isList) {
                    std::size_t size = Info(p.type).size;
                    if (size > bytes_.size() - pos_) Truncated(element, item);
                    if (slots && (*slots)[k] >= 0)
                        store((*slots)[k], item, Decode(bytes_.data() + pos_, p.type, swap));
                    pos_ += size;
                    continue;
                }
                std::size_t countSize = Info(p.countType).size;
                if (countSize > bytes_.size() - pos_) Truncated(element, item);
                double n = Decode(bytes_.data() + pos_, p.countType, swap);
                pos_ += countSize;
                if (n < 0)
                    ThrowInput("{}: PLY element '{}' item {}: list '{}' has negative length {}", path_,
                               element.name, item, p.name, n);
                std::size_t itemSize = Info(p.type).size;
                if (n > double((bytes_.size() - pos_) / itemSize)) Truncated(element, item);
                pos_ += std::size_t(n) * itemSize;
            }
        }
    }

    std::string_view Token(const PlyElement& element, uint64_t item) {
        const char* data = reinterpret_cast<const char*>(bytes_.data());
        while (pos_ < bytes_.size() &&
               (data[pos_] == ' ' || data[pos_] == '\t' || data[pos_] == '\r' || data[pos_] == '\n'))
            ++pos_;
        std::size_t start = pos_;
        while (pos_ < bytes_.size() && data[pos_] != ' ' && data[pos_] != '\t' && data[pos_] != '\r' &&
               data[pos_] != '\n')
            ++pos_;
        if (pos_ == start) Truncated(element, item);
        return std::string_view(data + start, pos_ - start);
    }

    double Number(const PlyElement& element, uint64_t item, const PlyProperty& p, PlyType type) {
        std::string_view token = Token(element, item);
        double value = 0.0;
        const char* begin = token.data();
        if (!token.empty() && token[0] == '+') ++begin;
        auto [end, ec] = std::from_chars(begin, token.data() + token.size(), value);
        const TypeInfo& info = Info(type);
        bool ok = ec == std::errc() && end == token.data() + token.size();
        if (ok && info.isInteger) ok = value == std::floor(value) && value >= info.min && value <= info.max;
        if (type == PlyType::Float32) value = double(float(value));  // the value the file means
        if (!ok)
            ThrowInput("{}: PLY element '{}' item {} property '{}': bad {} value '{}'", path_, element.name,
                       item, p.name, info.name, Printable(token, 40));
        return value;
    }

    template <typename Store>
    void ReadAscii(const PlyElement& element, const std::vector<int>* slots, Store& store) {
        // An element without properties holds no data, whatever its count (a count of 4e18
        // walked for ever: found by fuzz/ply_points.cpp).
        const std::size_t tokens = element.properties.size();
        if (tokens == 0) return;
        // Every value takes at least two bytes (digit and separator): a count beyond that is a
        // truncated or hostile file, caught before anything is allocated for it.
        if (tokens > 0 && element.count > (bytes_.size() - pos_ + 1) / (2 * tokens))
            ThrowInput(
                "{}: PLY data truncated: element '{}' declares {} items, the file has room for at most {}",
                path_, element.name, element.count, (bytes_.size() - pos_ + 1) / (2 * tokens));
        for (uint64_t item = 0; item < element.count; ++item) {
            for (std::size_t k = 0; k < element.properties.size(); ++k) {
                const PlyProperty& p = element.properties[k];
                if (!p.isList) {
                    double value = Number(element, item, p, p.type);
                    if (slots && (*slots)[k] >= 0) store((*slots)[k], item, value);
                    continue;
                }
                double n = Number(element, item, p, p.countType);
                if (n < 0)
                    ThrowInput("{}: PLY element '{}' item {}: list '{}' has negative length {}", path_,
                               element.name, item, p.name, n);
                for (uint64_t m = 0; m < uint64_t(n); ++m) Number(element, item, p, p.type);
            }
        }
    }

    const std::string& path_;
    const std::vector<uint8_t>& bytes_;
    const PlyHeader& header_;
    std::size_t pos_;
};

}  // namespace

const char* PlyTypeName(PlyType type) { return Info(type).name; }

int PlyColumns::Find(std::string_view name) const {
    for (std::size_t k = 0; k < names.size(); ++k)
        if (names[k] == name) return int(k);
    return -1;
}

const std::vector<double>& PlyColumns::Column(std::string_view name) const {
    int k = Find(name);
    if (k < 0) ThrowInput("{}: element '{}' has no property '{}'", source, element, name);
    return values[k];
}

PlyType PlyColumns::Type(std::string_view name) const {
    int k = Find(name);
    if (k < 0) ThrowInput("{}: element '{}' has no property '{}'", source, element, name);
    return types[k];
}

PlyHeader ReadPlyHeader(const std::string& path) { return ParseHeader(path, ReadFileBytes(path)); }

void CheckPlyForImport(const std::string& path) {
    std::vector<uint8_t> bytes = ReadFileBytes(path);
    PlyHeader header = ParseHeader(path, bytes);
    if (header.format == PlyFormat::Ascii) {
        auto nul = std::find(bytes.begin(), bytes.end(), uint8_t(0));
        if (nul != bytes.end())
            ThrowInput("{}: ascii PLY file has a NUL byte at offset {}", path, std::size_t(nul - bytes.begin()));
    }
    // The last ascii value may lack its separator: one byte of slack.
    uint64_t left = bytes.size() - header.dataOffset + (header.format == PlyFormat::Ascii ? 1 : 0);
    for (const PlyElement& element : header.elements) {
        uint64_t itemBytes = 0;
        for (const PlyProperty& p : element.properties)
            itemBytes += header.format == PlyFormat::Ascii ? 2 : Info(p.isList ? p.countType : p.type).size;
        // An element without properties still costs the importer a loop iteration per item.
        itemBytes = std::max<uint64_t>(itemBytes, 1);
        if (element.count > left / itemBytes)
            ThrowInput("{}: PLY element '{}' declares {} items, more than the {} bytes after the header can hold",
                       path, element.name, element.count, bytes.size() - header.dataOffset);
        left -= element.count * itemBytes;
    }
    // Then the whole body, with holo's reader: every value must parse as its type and every
    // list length must fit its count type and the bytes left (a face claiming 2^31 indices in
    // an ascii file made assimp loop for minutes). Nothing is stored.
    if (header.elements.empty()) return;
    BodyReader reader(path, bytes, header);
    std::vector<int> none(header.elements.back().properties.size(), -1);
    reader.Read(header.elements.size() - 1, none, [](int, uint64_t, double) {});
}

PlyColumns ReadPlyElement(const std::string& path, std::string_view element,
                          std::span<const std::string> properties) {
    std::vector<uint8_t> bytes = ReadFileBytes(path);
    PlyHeader header = ParseHeader(path, bytes);
    std::size_t target = header.elements.size();
    for (std::size_t e = 0; e < header.elements.size(); ++e)
        if (header.elements[e].name == element) {
            target = e;
            break;
        }
    if (target == header.elements.size()) ThrowInput("{}: PLY file has no element '{}'", path, element);
    const PlyElement& el = header.elements[target];

    PlyColumns columns;
    columns.source = path;
    columns.element = std::string(element);
    std::vector<int> slots(el.properties.size(), -1);
    auto add = [&](std::size_t k) {
        slots[k] = int(columns.names.size());
        columns.names.push_back(el.properties[k].name);
        columns.types.push_back(el.properties[k].type);
    };
    if (properties.empty()) {
        for (std::size_t k = 0; k < el.properties.size(); ++k)
            if (!el.properties[k].isList) add(k);
    } else {
        for (const std::string& name : properties) {
            auto it = std::find_if(el.properties.begin(), el.properties.end(),
                                   [&](const PlyProperty& p) { return p.name == name; });
            if (it == el.properties.end())
                ThrowInput("{}: element '{}' has no property '{}'", path, element, name);
            if (it->isList)
                ThrowInput("{}: element '{}' property '{}' is a list, a scalar is expected", path, element,
                           name);
            if (slots[it - el.properties.begin()] < 0) add(std::size_t(it - el.properties.begin()));
        }
    }
    // The reader checks the count against the file size before these allocations are used.
    BodyReader reader(path, bytes, header);
    std::vector<std::vector<double>>& values = columns.values;
    values.resize(columns.names.size());
    bool sized = false;
    reader.Read(target, slots, [&](int slot, uint64_t item, double value) {
        if (!sized) {
            for (auto& column : values) column.resize(std::size_t(el.count));
            sized = true;
        }
        values[slot][item] = value;
    });
    for (auto& column : values) column.resize(std::size_t(el.count));
    columns.count = std::size_t(el.count);
    return columns;
}

PlyWriter::PlyWriter(std::size_t count, std::string element) : count_(count), element_(std::move(element)) {}

PlyWriter& PlyWriter::Comment(std::string text) {
    HOLO_CHECK(text.find('\n') == std::string::npos);
    comments_.push_back(std::move(text));
    return *this;
}

PlyWriter& PlyWriter::Add(std::string name, PlyType type, const void* data, std::size_t size) {
    HOLO_CHECK_MSG(size == count_, fmt::format("column '{}' has {} values, {} expected", name, size, count_));
    HOLO_CHECK(!name.empty() && name.find_first_of(" \t\r\n") == std::string::npos);
    for (const Column& c : columns_) HOLO_CHECK_MSG(c.name != name, "duplicate column " + name);
    columns_.push_back({std::move(name), type, data});
    return *this;
}

PlyWriter& PlyWriter::Int8(std::string name, std::span<const int8_t> v) {
    return Add(std::move(name), PlyType::Int8, v.data(), v.size());
}
PlyWriter& PlyWriter::Uchar(std::string name, std::span<const uint8_t> v) {
    return Add(std::move(name), PlyType::Uint8, v.data(), v.size());
}
PlyWriter& PlyWriter::Int16(std::string name, std::span<const int16_t> v) {
    return Add(std::move(name), PlyType::Int16, v.data(), v.size());
}
PlyWriter& PlyWriter::Uint16(std::string name, std::span<const uint16_t> v) {
    return Add(std::move(name), PlyType::Uint16, v.data(), v.size());
}
PlyWriter& PlyWriter::Int(std::string name, std::span<const int32_t> v) {
    return Add(std::move(name), PlyType::Int32, v.data(), v.size());
}
PlyWriter& PlyWriter::Uint(std::string name, std::span<const uint32_t> v) {
    return Add(std::move(name), PlyType::Uint32, v.data(), v.size());
}
PlyWriter& PlyWriter::Float(std::string name, std::span<const float> v) {
    return Add(std::move(name), PlyType::Float32, v.data(), v.size());
}
PlyWriter& PlyWriter::Double(std::string name, std::span<const double> v) {
    return Add(std::move(name), PlyType::Float64, v.data(), v.size());
}

namespace {

void AppendAscii(std::string& out, PlyType type, const void* data, std::size_t i) {
    switch (type) {
        case PlyType::Int8:
            fmt::format_to(std::back_inserter(out), "{}", int(static_cast<const int8_t*>(data)[i]));
            break;
        case PlyType::Uint8:
            fmt::format_to(std::back_inserter(out), "{}", int(static_cast<const uint8_t*>(data)[i]));
            break;
        case PlyType::Int16:
            fmt::format_to(std::back_inserter(out), "{}", static_cast<const int16_t*>(data)[i]);
            break;
        case PlyType::Uint16:
            fmt::format_to(std::back_inserter(out), "{}", static_cast<const uint16_t*>(data)[i]);
            break;
        case PlyType::Int32:
            fmt::format_to(std::back_inserter(out), "{}", static_cast<const int32_t*>(data)[i]);
            break;
        case PlyType::Uint32:
            fmt::format_to(std::back_inserter(out), "{}", static_cast<const uint32_t*>(data)[i]);
            break;
        // Shortest text that reads back to the same float / double.
        case PlyType::Float32:
            fmt::format_to(std::back_inserter(out), "{}", static_cast<const float*>(data)[i]);
            break;
        case PlyType::Float64:
            fmt::format_to(std::back_inserter(out), "{}", static_cast<const double*>(data)[i]);
            break;
    }
}

}  // namespace

void PlyWriter::Write(const std::string& path, PlyFormat format) const {
    std::string header = "ply\n";
    header += format == PlyFormat::Ascii                ? "format ascii 1.0\n"
              : format == PlyFormat::BinaryLittleEndian ? "format binary_little_endian 1.0\n"
                                                        : "format binary_big_endian 1.0\n";
    for (const std::string& c : comments_) header += "comment " + c + "\n";
    header += fmt::format("element {} {}\n", element_, count_);
    for (const Column& c : columns_) header += fmt::format("property {} {}\n", PlyTypeName(c.type), c.name);
    header += "end_header\n";

    const bool swap = (format == PlyFormat::BinaryBigEndian) != (std::endian::native == std::endian::big);
    std::size_t rowSize = 0;
    for (const Column& c : columns_) rowSize += Info(c.type).size;
    constexpr std::size_t kChunk = 4096;  // rows per write

    WriteFileAtomically(path, [&](AtomicFile& file) {
        file.Write(header);
        std::string text;
        std::vector<uint8_t> buffer;
        for (std::size_t begin = 0; begin < count_; begin += kChunk) {
            const std::size_t end = std::min(count_, begin + kChunk);
            if (format == PlyFormat::Ascii) {
                text.clear();
                for (std::size_t i = begin; i < end; ++i) {
                    for (std::size_t k = 0; k < columns_.size(); ++k) {
                        if (k) text.push_back(' ');
                        AppendAscii(text, columns_[k].type, columns_[k].data, i);
                    }
                    text.push_back('\n');
                }
                file.Write(text);
                continue;
            }
            buffer.resize((end - begin) * rowSize);
            uint8_t* out = buffer.data();
            for (std::size_t i = begin; i < end; ++i)
                for (const Column& c : columns_) {
                    const std::size_t size = Info(c.type).size;
                    std::memcpy(out, static_cast<const uint8_t*>(c.data) + i * size, size);
                    if (swap) std::reverse(out, out + size);
                    out += size;
                }
            file.Write(buffer.data(), buffer.size());
        }
    });
}

}  // namespace holo
