#include "holo/util/json.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <string>

#include <fmt/format.h>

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
void Escape(std::string& out, const std::string& s) {
    out += '"';
    for (char c : s) {
        switch (c) {
            case '"': out += "\\\""; break;
            case '\\': out += "\\\\"; break;
            case '\n': out += "\\n"; break;
            case '\t': out += "\\t"; break;
            default:
                if (static_cast<unsigned char>(c) < 0x20) out += fmt::format("\\u{:04x}", int(c));
                else out += c;
        }
    }
    out += '"';
}
}  // namespace

void Json::DumpTo(std::string& out, int indent, int depth) const {
    auto newline = [&](int d) {
        if (indent > 0) {
            out += '\n';
            out.append(size_t(indent * d), ' ');
        }
    };
    std::visit(
        [&](auto&& v) {
            using T = std::decay_t<decltype(v)>;
            if constexpr (std::is_same_v<T, std::nullptr_t>) out += "null";
            else if constexpr (std::is_same_v<T, bool>) out += v ? "true" : "false";
            else if constexpr (std::is_same_v<T, int64_t>) out += fmt::format("{}", v);
            else if constexpr (std::is_same_v<T, double>) out += std::isfinite(v) ? fmt::format("{}", v) : "null";
            else if constexpr (std::is_same_v<T, std::string>) Escape(out, v);
            else if constexpr (std::is_same_v<T, std::shared_ptr<Array>>) {
                out += '[';
                for (size_t i = 0; i < v->size(); ++i) {
                    if (i) out += ',';
                    newline(depth + 1);
                    (*v)[i].DumpTo(out, indent, depth + 1);
                }
                if (!v->empty()) newline(depth);
                out += ']';
            } else {
                out += '{';
                for (size_t i = 0; i < v->size(); ++i) {
                    if (i) out += ',';
                    newline(depth + 1);
                    Escape(out, (*v)[i].first);
                    out += indent > 0 ? ": " : ":";
                    (*v)[i].second.DumpTo(out, indent, depth + 1);
                }
                if (!v->empty()) newline(depth);
                out += '}';
            }
        },
        value_);
}

std::string Json::Dump(int indent) const {
    std::string out;
    DumpTo(out, indent, 0);
    return out;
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

class JsonParser {
  public:
    JsonParser(const std::string& text, const std::string& where) : text_(text), where_(where) {}

    Json Document() {
        Json value = Value(0);
        Space();
        if (at_ != text_.size()) Fail("text after the JSON value");
        return value;
    }

  private:
    [[noreturn]] void Fail(const char* reason) const { ThrowInput("{}: offset {}: {}", where_, at_, reason); }
    void Space() {
        while (at_ < text_.size() && (text_[at_] == ' ' || text_[at_] == '\n' || text_[at_] == '\r' || text_[at_] == '\t'))
            ++at_;
    }
    bool Eat(char c) {
        Space();
        if (at_ < text_.size() && text_[at_] == c) return ++at_, true;
        return false;
    }
    void Expect(char c, const char* reason) {
        if (!Eat(c)) Fail(reason);
    }
    bool Word(const char* word) {
        const std::size_t n = std::char_traits<char>::length(word);
        if (text_.compare(at_, n, word) != 0) return false;
        at_ += n;
        return true;
    }

    Json Value(int depth) {
        if (depth > 64) Fail("nested too deeply");
        Space();
        if (at_ >= text_.size()) Fail("unexpected end");
        const char c = text_[at_];
        if (c == '{') {
            ++at_;
            Json object = Json::MakeObject();
            if (Eat('}')) return object;
            do {
                Space();
                if (at_ >= text_.size() || text_[at_] != '"') Fail("expected a string key");
                std::string key = String();
                Expect(':', "expected ':'");
                object[key] = Value(depth + 1);
            } while (Eat(','));
            Expect('}', "expected ',' or '}'");
            return object;
        }
        if (c == '[') {
            ++at_;
            Json array = Json::MakeArray();
            if (Eat(']')) return array;
            do array.Push(Value(depth + 1));
            while (Eat(','));
            Expect(']', "expected ',' or ']'");
            return array;
        }
        if (c == '"') return Json(String());
        if (Word("true")) return Json(true);
        if (Word("false")) return Json(false);
        if (Word("null")) return Json(nullptr);
        return Number();
    }

    std::string String() {
        ++at_;  // the opening quote
        std::string out;
        while (true) {
            if (at_ >= text_.size()) Fail("unterminated string");
            const char c = text_[at_++];
            if (c == '"') return out;
            if (static_cast<unsigned char>(c) < 0x20) Fail("control character in a string");
            if (c != '\\') {
                out += c;
                continue;
            }
            if (at_ >= text_.size()) Fail("unterminated escape");
            const char e = text_[at_++];
            switch (e) {
                case '"': out += '"'; break;
                case '\\': out += '\\'; break;
                case '/': out += '/'; break;
                case 'b': out += '\b'; break;
                case 'f': out += '\f'; break;
                case 'n': out += '\n'; break;
                case 'r': out += '\r'; break;
                case 't': out += '\t'; break;
                case 'u': {
                    if (at_ + 4 > text_.size()) Fail("short \\u escape");
                    unsigned code = 0;
                    for (int k = 0; k < 4; ++k) {
                        const char h = text_[at_++];
                        code = code * 16 + unsigned(std::isdigit(static_cast<unsigned char>(h)) ? h - '0'
                                                    : (h >= 'a' && h <= 'f')                  ? h - 'a' + 10
                                                    : (h >= 'A' && h <= 'F')                  ? h - 'A' + 10
                                                                                              : 99);
                        if (code > 0xFFFF) Fail("bad \\u escape");
                    }
                    // UTF-8 of the code unit (surrogate pairs are kept as two units: holo
                    // writes none).
                    if (code < 0x80) out += char(code);
                    else if (code < 0x800) out += char(0xC0 | (code >> 6)), out += char(0x80 | (code & 0x3F));
                    else
                        out += char(0xE0 | (code >> 12)), out += char(0x80 | ((code >> 6) & 0x3F)),
                            out += char(0x80 | (code & 0x3F));
                    break;
                }
                default: Fail("bad escape");
            }
        }
    }

    Json Number() {
        const std::size_t start = at_;
        auto digits = [&] {
            const std::size_t from = at_;
            while (at_ < text_.size() && std::isdigit(static_cast<unsigned char>(text_[at_]))) ++at_;
            return at_ > from;
        };
        if (at_ < text_.size() && text_[at_] == '-') ++at_;
        if (at_ < text_.size() && text_[at_] == '0') ++at_;
        else if (!digits()) Fail("expected a value");
        bool integer = true;
        if (at_ < text_.size() && text_[at_] == '.') {
            ++at_, integer = false;
            if (!digits()) Fail("expected digits after '.'");
        }
        if (at_ < text_.size() && (text_[at_] == 'e' || text_[at_] == 'E')) {
            ++at_, integer = false;
            if (at_ < text_.size() && (text_[at_] == '+' || text_[at_] == '-')) ++at_;
            if (!digits()) Fail("expected exponent digits");
        }
        const std::string number = text_.substr(start, at_ - start);
        if (integer && number.size() <= 18) return Json(int64_t(std::stoll(number)));
        const double v = std::strtod(number.c_str(), nullptr);
        if (!std::isfinite(v)) Fail("number out of range");
        return Json(v);
    }

    const std::string& text_;
    const std::string& where_;
    std::size_t at_ = 0;
};

}  // namespace

Json Json::Parse(const std::string& text, const std::string& where) { return JsonParser(text, where).Document(); }

}  // namespace holo
