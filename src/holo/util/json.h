// A small JSON value for what holo writes (timings.json, holo bench --json, eval tables):
// objects keep insertion order; numbers are printed with enough digits to round-trip. Printing
// and parsing go through the nlohmann-json library (json.cpp); this tree is what call sites
// build and read.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace holo {

class Json {
  public:
    using Object = std::vector<std::pair<std::string, Json>>;
    using Array = std::vector<Json>;

    Json() : value_(nullptr) {}
    Json(std::nullptr_t) : value_(nullptr) {}
    Json(bool b) : value_(b) {}
    Json(int v) : value_(int64_t(v)) {}
    Json(int64_t v) : value_(v) {}
    Json(uint64_t v) : value_(int64_t(v)) {}
    Json(double v) : value_(v) {}
    Json(const char* s) : value_(std::string(s)) {}
    Json(std::string s) : value_(std::move(s)) {}
    Json(Array a) : value_(std::make_shared<Array>(std::move(a))) {}
    static Json MakeObject() {
        Json j;
        j.value_ = std::make_shared<Object>();
        return j;
    }
    static Json MakeArray() { return Json(Array{}); }

    // Object access: inserts the key when missing. Dotted paths are not split.
    Json& operator[](const std::string& key);
    void Push(Json value);  // arrays
    bool IsObject() const { return std::holds_alternative<std::shared_ptr<Object>>(value_); }
    const Json* Find(const std::string& key) const;

    std::string Dump(int indent = 2) const;

    // Reading back what holo wrote (channel_power.json, ...): strict RFC 8259 JSON, nesting
    // at most 64 deep. Throws InputError "where: offset N: reason" on malformed text.
    static Json Parse(const std::string& text, const std::string& where);
    bool IsNull() const { return std::holds_alternative<std::nullptr_t>(value_); }
    bool IsArray() const { return std::holds_alternative<std::shared_ptr<Array>>(value_); }
    bool IsNumber() const { return std::holds_alternative<int64_t>(value_) || std::holds_alternative<double>(value_); }
    bool IsString() const { return std::holds_alternative<std::string>(value_); }
    double AsDouble() const;             // numbers; CHECKs the type
    const std::string& AsString() const; // strings; CHECKs the type
    const Array& Items() const;          // arrays; CHECKs the type

    using Variant =
        std::variant<std::nullptr_t, bool, int64_t, double, std::string, std::shared_ptr<Array>, std::shared_ptr<Object>>;
    const Variant& Value() const { return value_; }

  private:
    Variant value_;
};

// Sets root["a"]["b"]["c"] for the dotted path "a.b.c", creating objects on the way.
void SetPath(Json& root, const std::string& dottedPath, Json value);

}  // namespace holo
