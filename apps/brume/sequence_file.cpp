#include "sequence_file.h"
#include "brume/core/error.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <unistd.h>

namespace brume {

void writeSequenceFile(const std::string& path, int a, int b, const std::optional<Box>& box,
                       const std::optional<ChosenCoefficients>& chosen, int chosenFrame)
{
    nlohmann::json j;
    j["frames"] = {a, b};
    if (box) j["box"] = {{box->first.x, box->first.y, box->first.z}, {box->second.x, box->second.y, box->second.z}};
    if (chosen)
        j["chosen"] = {{"frame", chosenFrame}, {"sigma_t", chosen->sigmaT}, {"sigma_a", chosen->sigmaA}, {"sigma_s", chosen->sigmaS},
                       {"mean_density", chosen->meanDensity}, {"extent", chosen->extent}};
    const std::string tmp = path + ".tmp" + std::to_string(getpid());
    {
        std::ofstream out(tmp);
        out << j.dump(1) << "\n";
        if (!out) throw IoError(path + ": cannot write the sequence file");
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        std::remove(tmp.c_str());
        throw IoError(path + ": cannot write the sequence file");
    }
}

void readSequenceFile(const std::string& path, int a, int b, std::optional<Box>& box,
                      std::optional<ChosenCoefficients>& chosen, int& chosenFrame)
{
    try {
        std::ifstream in(path);
        const nlohmann::json j = nlohmann::json::parse(in);
        if (j.at("frames").at(0).get<int>() != a || j.at("frames").at(1).get<int>() != b)
            throw IoError(path + ": a sequence file for frames " + std::to_string(j["frames"][0].get<int>()) + "-" +
                          std::to_string(j["frames"][1].get<int>()) + ", not " + std::to_string(a) + "-" + std::to_string(b));
        if (j.contains("box")) {
            const auto& x = j["box"];
            box = std::make_pair(glm::dvec3(x[0][0].get<double>(), x[0][1].get<double>(), x[0][2].get<double>()),
                                 glm::dvec3(x[1][0].get<double>(), x[1][1].get<double>(), x[1][2].get<double>()));
        }
        if (j.contains("chosen")) {
            const auto& c = j["chosen"];
            ChosenCoefficients cc;
            cc.sigmaT = c.at("sigma_t").get<double>();
            cc.sigmaA = c.at("sigma_a").get<double>();
            cc.sigmaS = c.at("sigma_s").get<double>();
            cc.meanDensity = c.at("mean_density").get<double>();
            cc.extent = c.at("extent").get<double>();
            chosen = cc;
            chosenFrame = c.at("frame").get<int>();
        }
    } catch (const nlohmann::json::exception& e) {
        throw IoError(path + ": not a sequence file (" + std::string(e.what()) + ")");
    }
}

} // namespace brume
