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
        fs::remove_all(s.temporary, ec);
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

namespace {

/// Whether `p` lies inside the folder `dir` (lexically).
bool inside(const fs::path& p, const fs::path& dir) {
    const fs::path rel = p.lexically_normal().lexically_relative(dir.lexically_normal());
    return !rel.empty() && rel != "." && *rel.begin() != "..";
}

/// A folder a previous report left: it has index.html, and each sub-folder is a report page too
/// (crossval's pairs). Only such a folder (or an empty one) is replaced whole; any other folder
/// keeps what it holds.
bool replaceableFolder(const fs::path& dir) {
    std::error_code ec;
    // Never the working folder or one above it (`--report .`): those are merged into.
    const fs::path cwd = fs::current_path(ec);
    const fs::path abs = fs::absolute(dir, ec).lexically_normal();
    if (!ec && (fs::equivalent(abs, cwd, ec) || inside(cwd, abs)))
        return false;
    if (!fs::exists(dir / "index.html", ec))
        return fs::is_empty(dir, ec);
    for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.is_directory(ec) && !fs::exists(e.path() / "index.html", ec))
            return false;
    return true;
}

/// Move every entry of `from` into `to` (replacing files and folders of the same name), then
/// remove `from`.
void mergeInto(const fs::path& from, const fs::path& to, std::error_code& ec) {
    for (const auto& e : fs::directory_iterator(from, ec)) {
        const fs::path target = to / e.path().filename();
        if (e.is_directory(ec) && fs::is_directory(target, ec))
            fs::remove_all(target, ec); // a previous page of ours (a crossval pair)
        fs::rename(e.path(), target, ec);
        if (ec)
            return;
    }
    fs::remove(from, ec);
}

} // namespace

void OutputSet::commit() {
    checkCancelled();
    // From here on nothing checks the token: the renames are quick, and a signal only sets it.
    // A file whose final place lies in a staged folder (an EXR inside the report folder) moves
    // into that folder's temporary first, and then with it.
    std::vector<bool> absorbed(m_staged.size(), false);
    for (size_t i = 0; i < m_staged.size(); ++i)
        for (const Staged& f : m_staged)
            if (!m_staged[i].folder && f.folder && inside(m_staged[i].final, f.final)) {
                const fs::path to =
                    f.temporary / m_staged[i].final.lexically_normal().lexically_relative(
                                      f.final.lexically_normal());
                std::error_code ec;
                fs::create_directories(to.parent_path(), ec);
                fs::rename(m_staged[i].temporary, to, ec);
                if (ec)
                    throw InputError("", m_staged[i].option, m_staged[i].final.string(),
                                     "cannot write: " + ec.message());
                absorbed[i] = true;
                break;
            }
    for (size_t i = 0; i < m_staged.size(); ++i) {
        const Staged& s = m_staged[i];
        if (absorbed[i])
            continue;
        std::error_code ec;
        if (s.folder && fs::exists(s.final, ec)) {
            if (!replaceableFolder(s.final)) {
                mergeInto(s.temporary, s.final, ec);
                if (ec)
                    throw InputError("", s.option, s.final.string(),
                                     "cannot write into the folder: " + ec.message());
                continue;
            }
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
