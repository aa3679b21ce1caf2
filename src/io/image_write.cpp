#include "brume/core/error.h"
#include "brume/io/image.h"

#include <png.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <sys/stat.h>
#include <unistd.h>

namespace brume {
namespace {

std::string extensionOf(const std::string& path)
{
    size_t dot = path.rfind('.'), slash = path.rfind('/');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
    std::string e = path.substr(dot + 1);
    for (char& c : e) c = char(std::tolower((unsigned char)c));
    return e;
}

std::string folderOf(const std::string& path)
{
    size_t slash = path.rfind('/');
    if (slash == std::string::npos) return ".";
    return slash == 0 ? "/" : path.substr(0, slash);
}

// libpng prints its errors and warnings itself unless given handlers; brume reports one line of its own.
void pngError(png_structp png, png_const_charp msg)
{
    *static_cast<std::string*>(png_get_error_ptr(png)) = msg;
    png_longjmp(png, 1);
}
void pngWarning(png_structp, png_const_charp) {}

void writePng(FILE* f, const std::string& path, const Image& img)
{
    std::string pngMessage;
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &pngMessage, pngError, pngWarning);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!png || !info) {
        png_destroy_write_struct(&png, &info);
        throw IoError(path + ": cannot write PNG (out of memory)");
    }
    std::vector<unsigned char> row(size_t(img.width) * 4);
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        int err = errno;
        throw IoError(path + ": cannot write PNG: " + pngMessage + (err ? std::string(" (") + std::strerror(err) + ")" : ""));
    }
    errno = 0;  // so that the error handler's errno is the write's
    png_init_io(png, f);
    png_set_IHDR(png, info, png_uint_32(img.width), png_uint_32(img.height), 8, PNG_COLOR_TYPE_RGBA,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_sRGB(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
    png_write_info(png, info);
    for (int y = 0; y < img.height; ++y) {
        for (int x = 0; x < img.width; ++x) {
            const float* p = img.pixel(x, y);
            float a = std::min(std::max(p[3], 0.f), 1.f);
            // PNG alpha is straight: divide the premultiplied colour by alpha.
            for (int c = 0; c < 3; ++c) row[size_t(x) * 4 + size_t(c)] = linearToSrgb8(a > 0.f ? p[c] / a : 0.f);
            row[size_t(x) * 4 + 3] = (unsigned char)std::lround(a * 255.f);
        }
        png_write_row(png, row.data());
    }
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
}

} // namespace

unsigned char linearToSrgb8(float v)
{
    if (!(v > 0.f)) return 0;
    if (v >= 1.f) return 255;
    double s = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(double(v), 1.0 / 2.4) - 0.055;
    return (unsigned char)std::lround(s * 255.0);
}

void checkWritable(const std::string& path)
{
    std::string ext = extensionOf(path);
    if (ext != "exr" && ext != "png") throw IoError(path + ": unknown image type (use .exr or .png)");
    struct stat st{};
    if (stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) throw IoError(path + ": is a folder");
    std::string dir = folderOf(path);
    if (stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) throw IoError(path + ": folder " + dir + " does not exist");
    if (access(dir.c_str(), W_OK) != 0) throw IoError(path + ": folder " + dir + " is not writable");
}

namespace {

// Writes through `write` (given the temporary file's path and descriptor, which it closes) to a temporary
// file beside `path`, then renames it into place: the file is whole or absent.
void writeAtomically(const std::string& path, const std::function<void(const std::string& tmp, int fd)>& write)
{
    std::string dir = folderOf(path);
    std::string base = path.substr(path.rfind('/') == std::string::npos ? 0 : path.rfind('/') + 1);
    std::string tmpl = dir + "/." + base + ".tmpXXXXXX";
    std::vector<char> name(tmpl.begin(), tmpl.end());
    name.push_back('\0');
    int fd = mkstemp(name.data());
    if (fd < 0) throw IoError(path + ": cannot create a temporary file in " + dir + ": " + std::strerror(errno));
    std::string tmp(name.data());
    try {
        write(tmp, fd);
        if (chmod(tmp.c_str(), 0644) != 0 || std::rename(tmp.c_str(), path.c_str()) != 0)
            throw IoError(path + ": cannot move the finished image into place: " + std::strerror(errno));
    } catch (const Error& e) {
        std::remove(tmp.c_str());
        // Messages from the writers name the temporary file; the user knows only the output's name.
        std::string msg = e.what();
        for (size_t at; (at = msg.find(tmp)) != std::string::npos;) msg.replace(at, tmp.size(), path);
        throw IoError(msg);
    } catch (...) {
        std::remove(tmp.c_str());
        throw;
    }
}

} // namespace

void writeImage(const std::string& path, const Image& img)
{
    checkWritable(path);
    const std::string ext = extensionOf(path);
    writeAtomically(path, [&](const std::string& tmp, int fd) {
        if (ext == "png") {
            FILE* f = fdopen(fd, "wb");
            if (!f) throw IoError(path + ": cannot open temporary file");
            try {
                writePng(f, path, img);
            } catch (...) {
                std::fclose(f);
                throw;
            }
            if (std::fflush(f) != 0 || fsync(fileno(f)) != 0 || std::ferror(f)) {
                std::fclose(f);
                throw IoError(path + ": write failed: " + std::strerror(errno));
            }
            if (std::fclose(f) != 0) throw IoError(path + ": write failed: " + std::strerror(errno));
        } else {
            close(fd);
            writeExr(tmp, img);
        }
    });
}

void writeValueExr(const std::string& path, int width, int height, const std::vector<float>& values, const std::string& channel)
{
    checkWritable(path);
    if (extensionOf(path) != "exr") throw IoError(path + ": raw values go to an .exr file");
    writeAtomically(path, [&](const std::string& tmp, int fd) {
        close(fd);
        writeExrChannel(tmp, width, height, values, channel);
    });
}

} // namespace brume
