#include "brume/scene/frames.h"

#include "brume/core/error.h"
#include "brume/core/parse.h"

#include <algorithm>
#include <map>
#include <cctype>
#include <cstdio>
#include <cstdlib>

namespace brume {

FrameRange parseFrames(const std::string& text, const std::string& option)
{
    FrameRange r;
    const size_t dash = text.find('-', 1);
    try {
        r.first = int(parseInteger(text.substr(0, dash), option, 0, 1 << 30));
        r.last = dash == std::string::npos ? r.first : int(parseInteger(text.substr(dash + 1), option, 0, 1 << 30));
    } catch (const UsageError&) {
        throw UsageError(option + ": expected A-B (frame numbers, A <= B), got '" + text + "'");
    }
    if (r.last < r.first) throw UsageError(option + ": expected A-B with A <= B, got '" + text + "'");
    return r;
}

bool hasFramePattern(const std::string& path)
{
    return path.find('#') != std::string::npos || path.find("$F") != std::string::npos;
}

std::string frameFile(const std::string& path, int f)
{
    char num[32];
    const size_t hash = path.rfind('#'), dollar = path.rfind("$F");
    if (dollar != std::string::npos && (hash == std::string::npos || dollar > hash)) {
        size_t end = dollar + 2;
        int width = 0;
        while (end < path.size() && std::isdigit(static_cast<unsigned char>(path[end]))) width = width * 10 + (path[end++] - '0');
        std::snprintf(num, sizeof num, "%0*d", std::min(width, 12), f);
        return path.substr(0, dollar) + num + path.substr(end);
    }
    if (hash != std::string::npos) {
        size_t first = hash;
        while (first > 0 && path[first - 1] == '#') --first;
        std::snprintf(num, sizeof num, "%0*d", int(hash - first + 1), f);
        return path.substr(0, first) + num + path.substr(hash + 1);
    }
    std::snprintf(num, sizeof num, ".%04d", f);
    const size_t dot = path.rfind('.');
    return dot == std::string::npos ? path + num : path.substr(0, dot) + num + path.substr(dot);
}

Image mergeParts(const std::vector<Image>& parts, const std::vector<std::string>& names)
{
    if (parts.empty()) throw ValueError("merge: no parts");
    const Image& p0 = parts[0];
    const int W = p0.displayWidth > 0 ? p0.displayWidth : p0.width, H = p0.displayWidth > 0 ? p0.displayHeight : p0.height;
    Image out(W, H);
    for (const ImageChannel& c : p0.channels) out.channels.push_back({c.name, std::vector<float>(size_t(W) * size_t(H), 0.f)});
    std::vector<unsigned char> covered(size_t(W) * size_t(H), 0);
    std::map<std::string, double> sums;
    for (size_t k = 0; k < parts.size(); ++k) {
        const Image& p = parts[k];
        const std::string& name = names.at(k);
        const int pw = p.displayWidth > 0 ? p.displayWidth : p.width, ph = p.displayWidth > 0 ? p.displayHeight : p.height;
        if (pw != W || ph != H)
            throw ValueError(name + ": a part of a " + std::to_string(pw) + "x" + std::to_string(ph) + " frame, not " + std::to_string(W) + "x" +
                             std::to_string(H) + " like " + names[0]);
        if (p.channels.size() != p0.channels.size())
            throw ValueError(name + ": " + std::to_string(p.channels.size()) + " extra layers' channels, not " + std::to_string(p0.channels.size()) + " like " + names[0]);
        for (size_t c = 0; c < p.channels.size(); ++c)
            if (p.channels[c].name != p0.channels[c].name)
                throw ValueError(name + ": channel '" + p.channels[c].name + "' where " + names[0] + " has '" + p0.channels[c].name + "'");
        if (p.originX < 0 || p.originY < 0 || p.originX + p.width > W || p.originY + p.height > H)
            throw ValueError(name + ": its data window lies outside the frame");
        for (int y = 0; y < p.height; ++y)
            for (int x = 0; x < p.width; ++x) {
                const size_t to = size_t(p.originY + y) * size_t(W) + size_t(p.originX + x), from = size_t(y) * size_t(p.width) + size_t(x);
                if (covered[to]++) throw ValueError(name + ": pixel " + std::to_string(p.originX + x) + "," + std::to_string(p.originY + y) + " is in another part too");
                std::copy_n(&p.rgba[4 * from], 4, &out.rgba[4 * to]);
                for (size_t c = 0; c < p.channels.size(); ++c) out.channels[c].values[to] = p.channels[c].values[from];
            }
        for (const auto& [key, value] : p.attributes)
            if (key.rfind(kStatsPrefix, 0) == 0) sums[key] += std::strtod(value.c_str(), nullptr);
    }
    const size_t missing = size_t(std::count(covered.begin(), covered.end(), 0));
    if (missing) throw ValueError("merge: the parts leave " + std::to_string(missing) + " pixels of the " + std::to_string(W) + "x" + std::to_string(H) + " frame uncovered");
    for (const auto& [key, value] : p0.attributes) {
        if (key == "brume/tile") continue;
        if (key.rfind(kStatsPrefix, 0) == 0) {
            char b[64];
            std::snprintf(b, sizeof b, "%.17g", sums[key]);
            out.attributes.emplace_back(key, b);
        } else {
            out.attributes.emplace_back(key, value);
        }
    }
    out.attributes.emplace_back("brume/merged", std::to_string(parts.size()) + " parts");
    out.worldToCamera = p0.worldToCamera;
    return out;
}

} // namespace brume
