// Gaussian cube files (.cube: electron densities and orbitals from quantum chemistry codes), read here:
// a text format of two comment lines, the atom count and origin, three lines of a point count and an axis
// step each, the atoms, and the values with the third axis fastest (Gaussian's cubegen documentation).
// Placement as the format says: point (i, j, k) at origin + i v1 + j v2 + k v3, axes that may be tilted,
// in Bohr when the counts are positive and in Angstrom when they are negative; brume keeps the file's
// unit as its world unit (info says which). With a negative atom count the file holds several orbitals
// per point, listed after the atoms; the first is read.
#include "brume/core/error.h"
#include "dense.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace brume {

DenseGrid readCube(const std::string& path)
{
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) throw IoError(path + ": no such file");
    const uint64_t size = uint64_t(in.tellg());
    in.seekg(0);
    std::string c1, c2, line;
    std::getline(in, c1);
    std::getline(in, c2);
    auto numbers = [&](size_t n, const char* what) {
        if (!std::getline(in, line)) throw IoError(path + ": the cube header ends before its " + what);
        std::istringstream s(line);
        std::vector<double> v;
        double x;
        while (v.size() < n && s >> x) v.push_back(x);
        if (v.size() < n) throw IoError(path + ": bad cube " + what + " line: '" + line.substr(0, 60) + "'");
        for (double d : v)
            if (!std::isfinite(d)) throw IoError(path + ": cube " + what + " line holds a value that is not finite");
        return v;
    };
    std::vector<double> head = numbers(4, "atom count and origin");
    const long atoms = long(head[0]);
    if (head[0] != double(atoms) || std::labs(atoms) > 1000000) throw IoError(path + ": cube atom count " + std::to_string(head[0]) + " is not a count");
    DenseGrid g;
    int64_t n[3];
    bool angstrom = false;
    for (int a = 0; a < 3; ++a) {
        std::vector<double> ax = numbers(4, "axis");
        if (ax[0] != std::floor(ax[0]) || ax[0] == 0 || std::abs(ax[0]) > 65536) throw IoError(path + ": cube axis point count " + std::to_string(ax[0]) + " out of range");
        n[a] = int64_t(std::abs(ax[0]));
        angstrom = angstrom || ax[0] < 0;
        for (int r = 0; r < 3; ++r) g.worldFromIndex[a][r] = ax[size_t(r + 1)];
    }
    g.worldFromIndex[3] = glm::dvec4(head[1], head[2], head[3], 1.0);
    if (glm::determinant(glm::dmat3(g.worldFromIndex)) == 0.0) throw IoError(path + ": the cube's axes are degenerate");
    const std::string unit = angstrom ? "Angstrom" : "Bohr";
    g.about.push_back("  units: " + unit + " (the cube's own; world coordinates are in " + unit + ")");
    g.about.push_back("  comment: " + c1.substr(0, 120));
    char b[256];
    for (long i = 0; i < std::labs(atoms); ++i) {
        std::vector<double> at = numbers(5, "atom");
        if (i < 200) {
            std::snprintf(b, sizeof b, "  atom %ld: Z %g, charge %g, at %.6g %.6g %.6g %s", i + 1, at[0], at[1], at[2], at[3], at[4], unit.c_str());
            g.about.push_back(b);
        }
    }
    if (std::labs(atoms) > 200) g.about.push_back("  ... " + std::to_string(std::labs(atoms) - 200) + " more atoms");
    size_t perPoint = 1;
    if (atoms < 0) {
        // The orbitals' count and numbers, possibly over several lines.
        long m = 0;
        if (!(in >> m) || m < 1 || m > 100000) throw IoError(path + ": bad cube orbital count after the atoms");
        for (long i = 0; i < m; ++i) {
            long id;
            if (!(in >> id)) throw IoError(path + ": the cube's orbital list ends early");
        }
        perPoint = size_t(m);
        g.about.push_back("  " + std::to_string(m) + " orbitals per point; the first is read");
    }
    for (int a = 0; a < 3; ++a) g.n[a] = n[a];
    const size_t count = size_t(n[0] * n[1] * n[2]);
    // A value takes at least 2 characters (a digit and a separator).
    checkDeclared(path, 2.0 * double(count) * double(perPoint), double(size), "text values (at least 2 bytes each)");
    g.values.resize(count);
    std::string token;
    // File order: the first axis slowest, the third fastest; brume's arrays have the first fastest.
    for (int64_t i = 0; i < n[0]; ++i)
        for (int64_t j = 0; j < n[1]; ++j)
            for (int64_t k = 0; k < n[2]; ++k)
                for (size_t m = 0; m < perPoint; ++m) {
                    if (!(in >> token)) throw IoError(path + ": the cube holds fewer values than its " + std::to_string(count) + " points");
                    char* end = nullptr;
                    double v = std::strtod(token.c_str(), &end);
                    if (end == token.c_str() || *end) throw IoError(path + ": cube value '" + token.substr(0, 30) + "' is not a number");
                    if (m == 0) g.values[size_t((k * n[1] + j) * n[0] + i)] = float(v);
                }
    countNonFinite(g);
    return g;
}

} // namespace brume
