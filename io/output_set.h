#pragma once
/// \file output_set.h
/// The outputs of one run as one transaction (docs/outputs.md, "Atomic outputs"): every file and
/// folder is written under a temporary name beside its final one (`DIR/.tmp-PID-NAME`) and all
/// are renamed into place together by commit(). An error, a Ctrl-C or a SIGTERM before that
/// (the destructor) removes every temporary, so nothing partial is left and the previous outputs
/// — a whole previous report folder included — stay as they were. Single-threaded.

#include <filesystem>
#include <vector>

#include "core/render_harness.h"

namespace dvrx {

class OutputSet {
public:
    /// `cancel` (may be null) is checked before each output is staged and at commit: a run that
    /// was cancelled stops between files, with Cancelled.
    explicit OutputSet(const CancelToken* cancel = nullptr) : m_cancel(cancel) {}
    ~OutputSet();
    OutputSet(const OutputSet&) = delete;
    OutputSet& operator=(const OutputSet&) = delete;

    /// The temporary path to write the file `finalPath` to (its folder must exist). Throws
    /// Cancelled when the token reads cancelled, InputError (field `option`) when `finalPath` is a
    /// folder.
    std::filesystem::path file(const std::filesystem::path& finalPath,
                               const std::string& option = "-o");
    /// A new, empty temporary folder to build the folder `finalDir` in (its parents are created).
    /// At commit a previous folder of that name is moved aside, the new one renamed in, and the
    /// previous one removed: the old folder is replaced only by a complete new one.
    std::filesystem::path folder(const std::filesystem::path& finalDir,
                                 const std::string& option = "--report");

    /// Throws Cancelled when the token reads cancelled.
    void checkCancelled() const;

    /// Rename every staged output onto its final name, in staging order; renames nothing and
    /// throws Cancelled when the token reads cancelled first. InputError when a rename fails.
    void commit();

    /// The final path of a staged temporary path (or of a file inside a staged folder); the path
    /// itself when it is not staged.
    std::filesystem::path finalPathOf(const std::filesystem::path& temporary) const;

private:
    struct Staged {
        std::filesystem::path temporary, final;
        bool folder = false;
        std::string option;
    };
    const CancelToken* m_cancel;
    std::vector<Staged> m_staged;
    bool m_committed = false;
};

/// `DIR/.tmp-PID-NAME` for `finalPath` = DIR/NAME: the name every temporary output has.
std::filesystem::path temporaryOutputPath(const std::filesystem::path& finalPath);

} // namespace dvrx
