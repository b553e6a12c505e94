#include "holo/batch/manifest.h"

#include <cstdio>
#include <filesystem>

#include <fmt/format.h>

#include "holo/batch/sha256.h"
#include "holo/io/file.h"
#include "holo/util/error.h"

namespace holo {

namespace fs = std::filesystem;

namespace {

std::string Text(const Json* json) { return json && json->IsString() ? json->AsString() : std::string(); }

Json TimingsJson(const ItemTimings& t) {
    Json json = Json::MakeObject();
    json["render_ms"] = t.renderMs, json["write_ms"] = t.writeMs, json["hash_ms"] = t.hashMs, json["total_ms"] = t.totalMs;
    return json;
}

Json FilesJson(const std::vector<ItemFile>& files) {
    Json list = Json::MakeArray();
    for (const ItemFile& f : files) {
        Json file = Json::MakeObject();
        file["name"] = f.name, file["bytes"] = f.bytes, file["sha256"] = f.sha256;
        list.Push(file);
    }
    return list;
}

// Parses one entry's text; nullopt when it is not an object with a name.
std::optional<Json> ParseEntry(const std::string& text, const std::string& where) {
    try {
        Json entry = Json::Parse(text, where);
        if (entry.IsObject() && !Text(entry.Find("name")).empty()) return entry;
    } catch (const InputError&) {
    }
    return std::nullopt;
}

}  // namespace

Json ManifestEntry(const BatchJob& job, const BatchItem& item, const ItemRecord& record, const std::string& worker) {
    Json entry = Json::MakeObject();
    entry["index"] = item.index;
    entry["name"] = item.name;
    entry["inputs"] = ItemInputs(job, item);
    entry["files"] = FilesJson(record.files);
    Json timings = TimingsJson(record.timings);
    timings["worker"] = worker;
    entry["timings"] = timings;
    return entry;
}

Json RecordJson(const ItemRecord& record) {
    Json json = Json::MakeObject();
    json["files"] = FilesJson(record.files);
    json["timings"] = TimingsJson(record.timings);
    return json;
}

ItemRecord RecordFromJson(const Json& json, const std::string& where) {
    ItemRecord record;
    const Json* files = json.Find("files");
    const Json* timings = json.Find("timings");
    if (!files || !files->IsArray() || !timings || !timings->IsObject()) ThrowInput("{}: malformed item record", where);
    for (const Json& f : files->Items()) {
        const Json* bytes = f.Find("bytes");
        record.files.push_back({Text(f.Find("name")), bytes && bytes->IsNumber() ? uint64_t(bytes->AsDouble()) : 0,
                                Text(f.Find("sha256"))});
    }
    auto ms = [&](const char* key) {
        const Json* v = timings->Find(key);
        return v && v->IsNumber() ? v->AsDouble() : 0.0;
    };
    record.timings = {ms("render_ms"), ms("write_ms"), ms("hash_ms"), ms("total_ms")};
    return record;
}

std::map<std::string, Json> ReadManifestEntries(const std::string& outDir) {
    std::map<std::string, Json> entries;
    const std::string manifest = (fs::path(outDir) / kManifestName).string();
    std::error_code ec;
    if (fs::is_regular_file(manifest, ec)) {
        const std::vector<uint8_t> bytes = ReadFileBytes(manifest);
        std::optional<Json> doc;
        try {
            doc = Json::Parse(std::string(bytes.begin(), bytes.end()), manifest);
        } catch (const InputError&) {
            // A damaged manifest: every item is checked against its folder again.
        }
        const Json* items = doc ? doc->Find("items") : nullptr;
        if (items && items->IsArray())
            for (const Json& entry : items->Items())
                if (entry.IsObject() && !Text(entry.Find("name")).empty()) entries[Text(entry.Find("name"))] = entry;
    }
    const std::string journal = (fs::path(outDir) / kJournalName).string();
    if (fs::is_regular_file(journal, ec)) {
        const std::vector<uint8_t> bytes = ReadFileBytes(journal);
        std::string text(bytes.begin(), bytes.end());
        std::size_t start = 0;
        while (start < text.size()) {
            std::size_t end = text.find('\n', start);
            if (end == std::string::npos) break;  // a torn last line
            if (auto entry = ParseEntry(text.substr(start, end - start), journal)) entries[Text(entry->Find("name"))] = *entry;
            start = end + 1;
        }
    }
    return entries;
}

bool EntryComplete(const Json& entry, const BatchJob& job, const BatchItem& item, const std::string& outDir, bool verify) {
    const Json* inputs = entry.Find("inputs");
    if (!inputs || inputs->Dump(0) != ItemInputs(job, item).Dump(0)) return false;
    const Json* files = entry.Find("files");
    if (!files || !files->IsArray() || files->Items().empty()) return false;
    const fs::path folder = fs::path(outDir) / item.name;
    for (const Json& f : files->Items()) {
        const std::string name = Text(f.Find("name"));
        const Json* bytes = f.Find("bytes");
        if (name.empty() || name.find('/') != std::string::npos || !bytes || !bytes->IsNumber()) return false;
        std::error_code ec;
        const fs::path path = folder / name;
        if (!fs::is_regular_file(path, ec) || fs::file_size(path, ec) != uint64_t(bytes->AsDouble()) || ec) return false;
        if (verify && Sha256File(path.string()) != Text(f.Find("sha256"))) return false;
    }
    return true;
}

void AppendJournal(const std::string& outDir, const Json& entry) {
    const std::string journal = (fs::path(outDir) / kJournalName).string();
    const std::string line = entry.Dump(0) + "\n";
    std::FILE* file = std::fopen(journal.c_str(), "ab");
    if (!file) ThrowInput("{}: cannot append ({})", journal, std::strerror(errno));
    const bool ok = std::fwrite(line.data(), 1, line.size(), file) == line.size();
    if (std::fclose(file) != 0 || !ok) ThrowInput("{}: write error", journal);
}

void WriteManifest(const std::string& outDir, const BatchJob& job, const std::map<std::string, Json>& entries,
                   const Json& run) {
    Json doc = Json::MakeObject();
    doc["format"] = "holo batch manifest";
    doc["version"] = 1;
    doc["job"] = fs::absolute(job.source).lexically_normal().string();
    doc["items_total"] = int64_t(job.items.size());
    Json items = Json::MakeArray();
    int64_t complete = 0;
    for (const BatchItem& item : job.items) {
        auto found = entries.find(item.name);
        if (found == entries.end()) continue;
        Json entry = found->second;
        entry["index"] = item.index;
        items.Push(entry);
        ++complete;
    }
    doc["items_complete"] = complete;
    doc["items"] = items;
    doc["run"] = run;
    WriteFileAtomically((fs::path(outDir) / kManifestName).string(),
                        [&](AtomicFile& file) { file.Write(doc.Dump() + "\n"); });
    std::error_code ec;
    fs::remove(fs::path(outDir) / kJournalName, ec);
}

}  // namespace holo
