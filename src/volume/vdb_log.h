// Private to brume's libraries: OpenVDB set up once, with its log routed through brume's messages.
#pragma once
#include <string>

namespace brume {

// openvdb::initialize(), once, then OpenVDB's log replaced by one-line `brume: warning: FILE: ...` messages.
void initOpenVdb();

// Whether OpenVDB's warnings are printed (setLibraryWarnings in volume.h).
bool libraryWarnings();

// While alive, OpenVDB's messages on this thread name `path`.
class ReadingFile {
public:
    explicit ReadingFile(const std::string& path);
    ~ReadingFile();
    ReadingFile(const ReadingFile&) = delete;
    ReadingFile& operator=(const ReadingFile&) = delete;

private:
    const std::string* mPrevious;
};

} // namespace brume
