#include "brume/core/error.h"
#include "brume/io/image.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfMatrixAttribute.h>
#include <ImfStringAttribute.h>

namespace brume {

void writeExr(const std::string& path, const Image& img)
{
    try {
        const bool part = img.displayWidth > 0;
        const Imath::Box2i display(Imath::V2i(0, 0), Imath::V2i((part ? img.displayWidth : img.width) - 1,
                                                                (part ? img.displayHeight : img.height) - 1));
        const Imath::Box2i data(Imath::V2i(img.originX, img.originY),
                                Imath::V2i(img.originX + img.width - 1, img.originY + img.height - 1));
        Imf::Header header(display, part ? data : display);
        header.compression() = Imf::ZIP_COMPRESSION;
        const char* names[4] = {"R", "G", "B", "A"};
        for (const char* n : names) header.channels().insert(n, Imf::Channel(Imf::FLOAT));
        for (const ImageChannel& c : img.channels) header.channels().insert(c.name.c_str(), Imf::Channel(Imf::FLOAT));
        for (const auto& [k, v] : img.attributes) header.insert(k, Imf::StringAttribute(v));
        if (img.worldToCamera.size() == 16) {
            const float* m = img.worldToCamera.data();
            header.insert("worldToCamera", Imf::M44fAttribute(Imath::M44f(m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8], m[9], m[10],
                                                                          m[11], m[12], m[13], m[14], m[15])));
        }
        Imf::FrameBuffer fb;
        // Slices address pixels by their position in the display window: the data window's corner first.
        const ptrdiff_t xs = 4 * sizeof(float), ys = xs * img.width;
        const ptrdiff_t first = part ? ptrdiff_t(img.originX) * xs + ptrdiff_t(img.originY) * ys : 0;
        for (int c = 0; c < 4; ++c)
            fb.insert(names[c], Imf::Slice(Imf::FLOAT, (char*)(img.rgba.data() + c) - first, size_t(xs), size_t(ys)));
        const ptrdiff_t cfirst = part ? (ptrdiff_t(img.originX) + ptrdiff_t(img.originY) * img.width) * ptrdiff_t(sizeof(float)) : 0;
        for (const ImageChannel& c : img.channels)
            fb.insert(c.name.c_str(), Imf::Slice(Imf::FLOAT, (char*)c.values.data() - cfirst, sizeof(float), sizeof(float) * size_t(img.width)));
        Imf::OutputFile out(path.c_str(), header);
        out.setFrameBuffer(fb);
        out.writePixels(img.height);
    } catch (const std::exception& e) {
        throw IoError(path + ": cannot write EXR: " + e.what());
    }
}

void writeExrChannel(const std::string& path, int width, int height, const std::vector<float>& values, const std::string& channel)
{
    try {
        Imf::Header header(width, height);
        header.compression() = Imf::ZIP_COMPRESSION;
        header.channels().insert(channel.c_str(), Imf::Channel(Imf::FLOAT));
        Imf::FrameBuffer fb;
        fb.insert(channel.c_str(), Imf::Slice(Imf::FLOAT, (char*)values.data(), sizeof(float), sizeof(float) * size_t(width)));
        Imf::OutputFile out(path.c_str(), header);
        out.setFrameBuffer(fb);
        out.writePixels(height);
    } catch (const std::exception& e) {
        throw IoError(path + ": cannot write EXR: " + e.what());
    }
}

Image readExr(const std::string& path)
{
    try {
        Imf::InputFile in(path.c_str());
        Imath::Box2i dw = in.header().dataWindow();
        const Imath::Box2i disp = in.header().displayWindow();
        Image img(dw.max.x - dw.min.x + 1, dw.max.y - dw.min.y + 1);
        if (dw != disp) {  // a part of a frame (frames are written with their display window at 0, 0)
            img.displayWidth = disp.max.x - disp.min.x + 1;
            img.displayHeight = disp.max.y - disp.min.y + 1;
            img.originX = dw.min.x - disp.min.x;
            img.originY = dw.min.y - disp.min.y;
        }
        const char* names[4] = {"R", "G", "B", "A"};
        size_t xs = 4 * sizeof(float), ys = xs * size_t(img.width);
        char* base = (char*)img.rgba.data() - (size_t(dw.min.x) * xs + size_t(dw.min.y) * ys);
        Imf::FrameBuffer fb;
        for (int c = 0; c < 4; ++c)
            fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), xs, ys, 1, 1, c == 3 ? 1.0 : 0.0));
        // Every other channel (AOVs), in the file's order.
        for (auto it = in.header().channels().begin(); it != in.header().channels().end(); ++it) {
            const std::string name = it.name();
            if (name == "R" || name == "G" || name == "B" || name == "A") continue;
            img.channels.push_back({name, std::vector<float>(size_t(img.width) * size_t(img.height))});
        }
        for (ImageChannel& c : img.channels) {
            char* cb = (char*)c.values.data() - (size_t(dw.min.x) + size_t(dw.min.y) * size_t(img.width)) * sizeof(float);
            fb.insert(c.name.c_str(), Imf::Slice(Imf::FLOAT, cb, sizeof(float), sizeof(float) * size_t(img.width)));
        }
        in.setFrameBuffer(fb);
        in.readPixels(dw.min.y, dw.max.y);
        for (auto it = in.header().begin(); it != in.header().end(); ++it) {
            if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute())) img.attributes.emplace_back(it.name(), s->value());
            if (const auto* m = dynamic_cast<const Imf::M44fAttribute*>(&it.attribute()); m && std::string(it.name()) == "worldToCamera")
                for (int r = 0; r < 4; ++r)
                    for (int c = 0; c < 4; ++c) img.worldToCamera.push_back(m->value()[r][c]);
        }
        return img;
    } catch (const std::exception& e) {
        throw IoError(path + ": cannot read EXR: " + e.what());
    }
}

} // namespace brume
