#include "io/output_set.h"

#include <system_error>
#include <unistd.h>

#include "core/error.h"

namespace dvrx {

namespace fs = std::filesystem;

namespace {

/// "report/" names the folder "report": drop a trailing separator.
fs::path withoutTrailingSlash(const fs::path& p) {
    return p.has_filename() || !p.has_parent_path() ? p : p.parent_path();
}

} // namespace

fs::path temporaryOutputPath(const fs::path& finalPath) {
    const fs::path p = withoutTrailingSlash(finalPath);
    return p.parent_path() / (".tmp-" + std::to_string(::getpid()) + "-" + p.filename().string());
}

OutputSet::~OutputSet() {
    if (m_committed)
        return;
    for (const Staged& s : m_staged) {
        std::error_code ec;
        (void)s; // MUTATION
    }
}

void OutputSet::checkCancelled() const {
    if (m_cancel && m_cancel->cancelled())
        throw Cancelled();
}

fs::path OutputSet::file(const fs::path& finalPath, const std::string& option) {
    checkCancelled();
    std::error_code ec;
    if (fs::is_directory(finalPath, ec))
        throw InputError("", option, finalPath.string(), "is a folder, not a file");
    const fs::path tmp = temporaryOutputPath(finalPath);
    fs::remove_all(tmp, ec); // a leftover of this same pid: not ours to keep
    m_staged.push_back({tmp, finalPath, false, option});
    return tmp;
}

fs::path OutputSet::folder(const fs::path& finalDir, const std::string& option) {
    checkCancelled();
    const fs::path dir = withoutTrailingSlash(finalDir);
    std::error_code ec;
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
        throw InputError("", option, finalDir.string(), "exists and is not a folder");
    const fs::path tmp = temporaryOutputPath(dir);
    if (!dir.parent_path().empty())
        fs::create_directories(dir.parent_path(), ec);
    fs::remove_all(tmp, ec);
    if (!fs::create_directory(tmp, ec))
        throw InputError("", option, finalDir.string(),
                         "cannot create the folder" + (ec ? ": " + ec.message() : std::string()));
    m_staged.push_back({tmp, dir, true, option});
    return tmp;
}

void OutputSet::commit() {
    checkCancelled();
    // From here on nothing checks the token: the renames are quick, and a signal only sets it.
    for (const Staged& s : m_staged) {
        std::error_code ec;
        if (s.folder && fs::exists(s.final, ec)) {
            const fs::path old = temporaryOutputPath(s.final).string() + "-old";
            fs::remove_all(old, ec);
            fs::rename(s.final, old, ec);
            if (!ec)
                fs::rename(s.temporary, s.final, ec);
            if (ec) {
                std::error_code ignored;
                if (!fs::exists(s.final, ignored))
                    fs::rename(old, s.final, ignored); // put the previous folder back
                throw InputError("", s.option, s.final.string(), "cannot replace: " + ec.message());
            }
            fs::remove_all(old, ec);
            continue;
        }
        fs::rename(s.temporary, s.final, ec);
        if (ec)
            throw InputError("", s.option, s.final.string(), "cannot write: " + ec.message());
    }
    m_committed = true;
}

fs::path OutputSet::finalPathOf(const fs::path& temporary) const {
    for (const Staged& s : m_staged) {
        if (temporary == s.temporary)
            return s.final;
        if (s.folder) {
            const fs::path rel = temporary.lexically_relative(s.temporary);
            if (!rel.empty() && *rel.begin() != "..")
                return s.final / rel;
        }
    }
    return temporary;
}

} // namespace dvrx
