// Set-1 cubic-spline TCP path length on the real ABB IRB140, through an installed libpathopt.
// Usage: pathopt_consumer <targets.csv>   (joint angles in degrees, '#' comments, one header line)
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <pathopt/pathopt.hpp>

namespace {

// Rows of comma-separated joint angles [deg], converted to radians once, here at the file boundary.
pathopt::RowMatrixXd read_targets_deg(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw pathopt::Error("cannot read " + path);
    std::vector<std::vector<double>> rows;
    std::string line;
    bool header = true;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#') continue;
        if (header) { header = false; continue; }
        std::vector<double> row;
        std::istringstream cells(line);
        std::string cell;
        while (std::getline(cells, cell, ',')) row.push_back(std::stod(cell) * M_PI / 180.0);
        if (!rows.empty() && row.size() != rows.front().size()) throw pathopt::Error(path + ": ragged rows");
        rows.push_back(row);
    }
    if (rows.empty()) throw pathopt::Error(path + ": no targets");
    pathopt::RowMatrixXd T(rows.size(), rows.front().size());
    for (std::size_t i = 0; i < rows.size(); ++i)
        for (std::size_t j = 0; j < rows[i].size(); ++j) T(i, j) = rows[i][j];
    return T;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: %s <targets.csv>\n", argv[0]);
        return 2;
    }
    try {
        const pathopt::Robot robot = pathopt::Robot::irb140();
        const pathopt::JointSpline path(pathopt::Interpolation::Cubic, read_targets_deg(argv[1]));
        const int density = 320;  // samples per segment [-]
        const pathopt::PathLength length = pathopt::path_length(robot, path, density);
        std::printf("%s, natural cubic, %d targets, density %d: %.4f m\n", robot.name().c_str(),
                    path.num_targets(), density, length.total);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 1;
    }
    return 0;
}
