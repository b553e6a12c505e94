#include "holo/util/json.h"

#include <cstdint>
#include <cmath>
#include <cstdlib>
#include <string>

#include <nlohmann/json.hpp>

#include "holo/util/error.h"

namespace holo {

Json& Json::operator[](const std::string& key) {
    if (std::holds_alternative<std::nullptr_t>(value_)) value_ = std::make_shared<Object>();
    HOLO_CHECK(IsObject());
    auto& object = *std::get<std::shared_ptr<Object>>(value_);
    for (auto& [k, v] : object)
        if (k == key) return v;
    object.emplace_back(key, Json());
    return object.back().second;
}

const Json* Json::Find(const std::string& key) const {
    if (!IsObject()) return nullptr;
    for (auto& [k, v] : *std::get<std::shared_ptr<Object>>(value_))
        if (k == key) return &v;
    return nullptr;
}

void Json::Push(Json value) {
    if (std::holds_alternative<std::nullptr_t>(value_)) value_ = std::make_shared<Array>();
    HOLO_CHECK(std::holds_alternative<std::shared_ptr<Array>>(value_));
    std::get<std::shared_ptr<Array>>(value_)->push_back(std::move(value));
}

namespace {

using Ordered = nlohmann::ordered_json;

// holo's tree to the library's, for printing. A double with an integral value below 2^53 is
// printed as an integer ("2", not "2.0"), as holo has always written it (readers and the batch
// manifest's comparison of re-read inputs rely on it); a non-finite double is null.
Ordered ToOrdered(const Json& value);

}  // namespace

std::string Json::Dump(int indent) const {
    // Invalid UTF-8 (a file name from a hostile folder) becomes U+FFFD instead of an exception.
    return ToOrdered(*this).dump(indent > 0 ? indent : -1, ' ', false, Ordered::error_handler_t::replace);
}

void SetPath(Json& root, const std::string& dottedPath, Json value) {
    Json* node = &root;
    size_t start = 0;
    while (true) {
        size_t dot = dottedPath.find('.', start);
        std::string part = dottedPath.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
        if (dot == std::string::npos) {
            (*node)[part] = std::move(value);
            return;
        }
        node = &(*node)[part];
        start = dot + 1;
    }
}

double Json::AsDouble() const {
    if (auto* i = std::get_if<int64_t>(&value_)) return double(*i);
    HOLO_CHECK_MSG(std::holds_alternative<double>(value_), "JSON value is not a number");
    return std::get<double>(value_);
}

const std::string& Json::AsString() const {
    HOLO_CHECK_MSG(IsString(), "JSON value is not a string");
    return std::get<std::string>(value_);
}

const Json::Array& Json::Items() const {
    HOLO_CHECK_MSG(IsArray(), "JSON value is not an array");
    return *std::get<std::shared_ptr<Array>>(value_);
}

namespace {

Ordered ToOrdered(const Json& value) {
    return std::visit(
        [](auto&& v) -> Ordered {
            using T = std::decay_t<decltype(v)>;
            if constexpr (std::is_same_v<T, double>) {
                if (!std::isfinite(v)) return nullptr;
                if (std::abs(v) < 9007199254740992.0 && v == std::trunc(v)) return int64_t(v);
                return v;
            } else if constexpr (std::is_same_v<T, std::shared_ptr<Json::Array>>) {
                Ordered array = Ordered::array();
                for (const Json& item : *v) array.push_back(ToOrdered(item));
                return array;
            } else if constexpr (std::is_same_v<T, std::shared_ptr<Json::Object>>) {
                Ordered object = Ordered::object();
                for (const auto& [key, item] : *v) object[key] = ToOrdered(item);
                return object;
            } else {
                return v;
            }
        },
        value.Value());
}

Json FromOrdered(const Ordered& value) {
    switch (value.type()) {
        case Ordered::value_t::boolean: return Json(value.get<bool>());
        case Ordered::value_t::number_integer: return Json(value.get<int64_t>());
        case Ordered::value_t::number_unsigned: {
            const uint64_t u = value.get<uint64_t>();
            return u <= uint64_t(INT64_MAX) ? Json(int64_t(u)) : Json(double(u));
        }
        case Ordered::value_t::number_float: return Json(value.get<double>());
        case Ordered::value_t::string: return Json(value.get<std::string>());
        case Ordered::value_t::array: {
            Json array = Json::MakeArray();
            for (const Ordered& item : value) array.Push(FromOrdered(item));
            return array;
        }
        case Ordered::value_t::object: {
            Json object = Json::MakeObject();
            for (const auto& [key, item] : value.items()) object[key] = FromOrdered(item);
            return object;
        }
        default: return Json(nullptr);
    }
}

// "syntax error while parsing value - unexpected end of input; ..." without the library's
// "[json.exception.parse_error.101] parse error at line 1, column 2: " in front.
std::string Reason(const std::string& what) {
    const std::size_t column = what.find("column ");
    const std::size_t colon = what.find(": ", column == std::string::npos ? 0 : column);
    std::string reason = colon == std::string::npos ? what : what.substr(colon + 2);
    const std::size_t bracket = reason.find("] ");
    if (reason.starts_with("[json.exception") && bracket != std::string::npos) reason = reason.substr(bracket + 2);
    // "; last read: '...'" would quote the file's bytes, which may be anything.
    const std::size_t quoted = reason.find("; last read:");
    return quoted == std::string::npos ? reason : reason.substr(0, quoted);
}

constexpr int kMaxDepth = 64;

// Where the nesting first goes past kMaxDepth (outside strings), for the message.
std::size_t DepthOffset(const std::string& text) {
    int depth = 0;
    bool inString = false;
    for (std::size_t k = 0; k < text.size(); ++k) {
        const char c = text[k];
        if (inString) {
            if (c == '\\') ++k;
            else if (c == '"') inString = false;
        } else if (c == '"') {
            inString = true;
        } else if ((c == '[' || c == '{') && ++depth > kMaxDepth) {
            return k;
        } else if (c == ']' || c == '}') {
            --depth;
        }
    }
    return text.size();
}

}  // namespace

// Strict RFC 8259 through the library (no comments, no trailing commas, valid UTF-8, numbers
// in double's range), nesting at most kMaxDepth deep (checked as the parser descends, so a
// hostile file cannot build a deep tree first).
Json Json::Parse(const std::string& text, const std::string& where) {
    struct TooDeep {};
    try {
        Ordered doc = Ordered::parse(text, [](int depth, Ordered::parse_event_t event, Ordered&) {
            if (depth >= kMaxDepth && (event == Ordered::parse_event_t::object_start ||
                                       event == Ordered::parse_event_t::array_start))
                throw TooDeep{};
            return true;
        });
        return FromOrdered(doc);
    } catch (const Ordered::parse_error& e) {
        ThrowInput("{}: offset {}: {}", where, e.byte, Reason(e.what()));
    } catch (const Ordered::out_of_range& e) {  // 406: a number beyond double's range
        // The message quotes the number: its first place in the text.
        const std::string what = e.what();
        const std::size_t open = what.find('\''), close = what.rfind('\'');
        const std::size_t at = open < close ? text.find(what.substr(open + 1, close - open - 1)) : std::string::npos;
        ThrowInput("{}: offset {}: number out of range", where, at == std::string::npos ? 0 : at);
    } catch (const TooDeep&) {
        ThrowInput("{}: offset {}: nested more than {} deep", where, DepthOffset(text), kMaxDepth);
    }
}

}  // namespace holo
