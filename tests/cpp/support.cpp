#include "support.hpp"

#include <cctype>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#ifndef PATHOPT_REFERENCE_DIR
#error "PATHOPT_REFERENCE_DIR must be defined (tests/cpp/CMakeLists.txt)"
#endif

namespace pathopt::test {

Robot make_robot(DhConvention convention, std::vector<DhJoint> joints, const std::string& name) {
    const auto n = static_cast<Eigen::Index>(joints.size());
    return Robot(name, convention, std::move(joints), Eigen::VectorXd::Constant(n, -kPi),
                 Eigen::VectorXd::Constant(n, kPi));
}

Robot planar_2r() {
    return make_robot(DhConvention::Standard, {{kPlanarA1, 0, 0, 0}, {kPlanarA2, 0, 0, 0}}, "planar-2r");
}

Robot random_robot(std::mt19937_64& rng, DhConvention convention) {
    std::uniform_int_distribution<int> size(1, 8), pick(0, 7), quarter(0, 3);
    std::uniform_real_distribution<double> length(-0.6, 0.6), angle(-kPi, kPi);
    const double special[] = {0.0, kPi / 2, -kPi / 2, kPi, -kPi, 3 * kPi / 2};
    auto maybe_zero = [&](double x) { return quarter(rng) == 0 ? 0.0 : x; };
    const int n = size(rng);
    std::vector<DhJoint> rows(n);
    for (auto& r : rows) {
        const int k = pick(rng);
        r.alpha = k < 6 ? special[k] : angle(rng);
        r.a = maybe_zero(length(rng));
        r.d = maybe_zero(length(rng));
        r.theta = maybe_zero(angle(rng));
    }
    return make_robot(convention, rows, "random");
}

RowMatrixXd random_configurations(const Robot& robot, int n, double margin, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    RowMatrixXd Q(n, robot.dof());
    for (int j = 0; j < robot.dof(); ++j) {
        const double range = robot.upper()[j] - robot.lower()[j];
        const double lo = robot.lower()[j] - margin * range, span = (1 + 2 * margin) * range;
        for (int i = 0; i < n; ++i) Q(i, j) = lo + unit(rng) * span;
    }
    return Q;
}

std::string reference_path(const std::string& file) { return std::string(PATHOPT_REFERENCE_DIR) + "/" + file; }

std::string read_text(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot read reference file " + path);
    std::ostringstream os;
    os << in.rdbuf();
    return os.str();
}

RowMatrixXd read_csv(const std::string& path) {
    std::istringstream in(read_text(path));
    std::string line;
    bool header = true;
    std::vector<std::vector<double>> rows;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#') continue;
        if (header) { header = false; continue; }
        std::vector<double> row;
        std::istringstream cells(line);
        std::string cell;
        while (std::getline(cells, cell, ',')) {
            char* end = nullptr;
            const double v = std::strtod(cell.c_str(), &end);
            if (end == cell.c_str() || *end != '\0') throw std::runtime_error(path + ": bad number '" + cell + "'");
            row.push_back(v);
        }
        if (!rows.empty() && row.size() != rows.front().size())
            throw std::runtime_error(path + ": rows of different lengths");
        rows.push_back(std::move(row));
    }
    if (rows.empty()) throw std::runtime_error(path + ": no data rows");
    RowMatrixXd out(rows.size(), rows.front().size());
    for (std::size_t i = 0; i < rows.size(); ++i)
        for (std::size_t j = 0; j < rows[i].size(); ++j) out(i, j) = rows[i][j];
    return out;
}

RowMatrixXd set1_targets_rad() { return read_csv(reference_path("irb140_set1_targets.csv")) * kDeg; }

// ---------------------------------------------------------------------------------------------
// Minimal recursive-descent JSON reader.

namespace {

struct Parser {
    const std::string& s;
    std::size_t i = 0;

    [[noreturn]] void fail(const std::string& what) const {
        throw std::runtime_error("JSON: " + what + " at offset " + std::to_string(i));
    }
    void ws() {
        while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    }
    void expect(char c) {
        ws();
        if (i >= s.size() || s[i] != c) fail(std::string("expected '") + c + "'");
        ++i;
    }
    std::string str() {
        expect('"');
        std::string out;
        while (i < s.size() && s[i] != '"') {
            if (s[i] == '\\') ++i;
            if (i < s.size()) out += s[i++];
        }
        if (i >= s.size()) fail("unterminated string");
        ++i;
        return out;
    }
    Json value() {
        ws();
        if (i >= s.size()) fail("unexpected end");
        Json v;
        const char c = s[i];
        if (c == '{') {
            v.type = Json::Type::Object;
            ++i;
            ws();
            if (s[i] == '}') { ++i; return v; }
            for (;;) {
                std::string key = str();
                expect(':');
                v.object[key] = value();
                ws();
                if (s[i] == ',') { ++i; continue; }
                expect('}');
                return v;
            }
        }
        if (c == '[') {
            v.type = Json::Type::Array;
            ++i;
            ws();
            if (s[i] == ']') { ++i; return v; }
            for (;;) {
                v.array.push_back(value());
                ws();
                if (s[i] == ',') { ++i; continue; }
                expect(']');
                return v;
            }
        }
        if (c == '"') {
            v.type = Json::Type::String;
            v.string = str();
            return v;
        }
        for (const char* word : {"true", "false", "null"}) {
            const std::string w(word);
            if (s.compare(i, w.size(), w) == 0) {
                i += w.size();
                if (w == "null") return v;
                v.type = Json::Type::Bool;
                v.boolean = w == "true";
                return v;
            }
        }
        char* end = nullptr;
        v.type = Json::Type::Number;
        v.number = std::strtod(s.c_str() + i, &end);
        if (end == s.c_str() + i) fail("bad value");
        i = static_cast<std::size_t>(end - s.c_str());
        return v;
    }
};

}  // namespace

Json Json::parse(const std::string& text) {
    Parser p{text};
    Json v = p.value();
    p.ws();
    if (p.i != text.size()) p.fail("trailing characters");
    return v;
}

const Json& Json::at(const std::string& key) const {
    if (type != Type::Object) throw std::runtime_error("JSON: not an object, looking up '" + key + "'");
    const auto it = object.find(key);
    if (it == object.end()) throw std::runtime_error("JSON: no key '" + key + "'");
    return it->second;
}

double Json::as_number() const {
    if (type != Type::Number) throw std::runtime_error("JSON: not a number");
    return number;
}

std::vector<double> Json::as_numbers() const {
    if (type != Type::Array) throw std::runtime_error("JSON: not an array");
    std::vector<double> out;
    for (const Json& v : array) out.push_back(v.as_number());
    return out;
}

const Json& paper_tables() {
    static const Json tables = Json::parse(read_text(reference_path("paper_tables.json")));
    return tables;
}

}  // namespace pathopt::test
