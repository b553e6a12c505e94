#include "holo/scene/import_guard.h"

#include <signal.h>
#include <unistd.h>

#include <array>
#include <cstdlib>
#include <cstring>
#include <string>

#include "holo/io/cleanup.h"
#include "holo/util/one_line.h"

namespace holo {
namespace {

constexpr std::array<int, 5> kCrashSignals{SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT};

bool gEnabled = false;
unsigned gSeconds = 0;
// The two messages, written before the import starts: a handler may not allocate or format.
char gCrashMessage[1200];
char gTimeMessage[1200];
std::size_t gCrashLength = 0, gTimeLength = 0;
// A stack of its own for the handler: a crash may be a stack overflow in a recursive parser.
alignas(16) char gAlternateStack[1 << 16];
struct sigaction gPrevious[kCrashSignals.size() + 1];
stack_t gPreviousStack;

void Finish(const char* message, std::size_t length) {
    ssize_t ignored = ::write(STDERR_FILENO, message, length);
    (void)ignored;
    RemoveRegisteredPartials();
    ::_exit(2);
}

void OnCrash(int) { Finish(gCrashMessage, gCrashLength); }
void OnAlarm(int) { Finish(gTimeMessage, gTimeLength); }

// Copies text into buffer (cut to fit), returns its length.
std::size_t Store(char* buffer, std::size_t size, const std::string& text) {
    const std::size_t n = std::min(text.size(), size - 1);
    std::memcpy(buffer, text.data(), n);
    buffer[n] = '\0';
    return n;
}

}  // namespace

void EnableImportGuard(unsigned seconds) {
    gEnabled = true;
    gSeconds = seconds;
    if (const char* value = std::getenv("HOLO_IMPORT_SECONDS"); value && *value) {
        char* end = nullptr;
        const unsigned long parsed = std::strtoul(value, &end, 10);
        if (end && *end == '\0' && parsed <= 86400) gSeconds = unsigned(parsed);
    }
}

GuardedImport::GuardedImport(const std::string& file) {
    if (!gEnabled) return;
    active_ = true;
    const std::string name = OneLine(file);
    gCrashLength = Store(gCrashMessage, sizeof gCrashMessage,
                         "holo: " + name + ": the scene importer crashed on this file (malformed or unsupported)\n");
    gTimeLength = Store(gTimeMessage, sizeof gTimeMessage,
                        "holo: " + name + ": the scene importer did not finish within " + std::to_string(gSeconds) +
                            " s (HOLO_IMPORT_SECONDS sets the limit)\n");
    stack_t stack{};
    stack.ss_sp = gAlternateStack;
    stack.ss_size = sizeof gAlternateStack;
    ::sigaltstack(&stack, &gPreviousStack);
    struct sigaction action {};
    action.sa_handler = OnCrash;
    action.sa_flags = SA_ONSTACK;
    sigemptyset(&action.sa_mask);
    for (std::size_t i = 0; i < kCrashSignals.size(); ++i) ::sigaction(kCrashSignals[i], &action, &gPrevious[i]);
    action.sa_handler = OnAlarm;
    ::sigaction(SIGALRM, &action, &gPrevious[kCrashSignals.size()]);
    if (gSeconds > 0) ::alarm(gSeconds);
    // For the guard's own tests: $HOLO_TEST_IMPORT_FAULT = "crash" or "hang" makes the guarded
    // import do so (no file is known to crash or hang assimp behind holo's checks).
    if (const char* fault = std::getenv("HOLO_TEST_IMPORT_FAULT")) {
        if (std::strcmp(fault, "crash") == 0) ::raise(SIGSEGV);
        if (std::strcmp(fault, "hang") == 0)
            for (;;) ::pause();
    }
}

GuardedImport::~GuardedImport() {
    if (!active_) return;
    ::alarm(0);
    for (std::size_t i = 0; i < kCrashSignals.size(); ++i) ::sigaction(kCrashSignals[i], &gPrevious[i], nullptr);
    ::sigaction(SIGALRM, &gPrevious[kCrashSignals.size()], nullptr);
    ::sigaltstack(&gPreviousStack, nullptr);
}

}  // namespace holo
