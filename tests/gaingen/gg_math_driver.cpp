// gg_math_driver - runs gaingen's n-state math (tools/gaingen/gg_math.cpp) on cases read from
// stdin, so tests/gaingen/test_dare.py can hold them to WPILib's own test vectors and to
// robotpy-wpimath. One case per line in, one result line out ("ok v..." or "err MESSAGE"):
//   dare    n m  A B Q R                      -> X (row-major)
//   lqr     n m  A B qelms[n] relms[m] dt delay -> K then S (continuous A, B; Bryson costs)
//   lqrm    n m  A B Q R dt                   -> K then S (continuous A, B; explicit costs)
//   kalman  n p  A C sx[n] sy[p] dt           -> K then P (continuous A, C)
//   latency n m  Ad Bd K dt delay             -> compensated K
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>

#include "gg_math.hpp"

namespace {

gg::Mat read_mat(std::istream &in, int rows, int cols) {
    gg::Mat m(rows, cols);
    for (int i = 0; i < rows; ++i) {
        for (int j = 0; j < cols; ++j) {
            in >> m(i, j);
        }
    }
    return m;
}

Eigen::VectorXd read_vec(std::istream &in, int n) {
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) {
        in >> v(i);
    }
    return v;
}

void print_ok(const gg::Mat &a, const gg::Mat *b = nullptr) {
    std::printf("ok");
    for (const gg::Mat *m : {&a, b}) {
        if (!m) {
            continue;
        }
        for (Eigen::Index i = 0; i < m->rows(); ++i) {
            for (Eigen::Index j = 0; j < m->cols(); ++j) {
                std::printf(" %.17g", (*m)(i, j));
            }
        }
    }
    std::printf("\n");
}

void print_err(const std::string &msg) {
    std::printf("err %s\n", msg.c_str());
}

void run(const std::string &line) {
    std::istringstream in(line);
    std::string op;
    int n = 0, m = 0;
    in >> op >> n >> m;
    if (op == "dare") {
        gg::Mat a = read_mat(in, n, n), b = read_mat(in, n, m), q = read_mat(in, n, n),
                r = read_mat(in, m, m), x;
        if (in.fail()) {
            return print_err("malformed case");
        }
        gg::DareError e = gg::dare(a, b, q, r, &x);
        e == gg::DareError::None ? print_ok(x) : print_err(gg::dare_error_text(e));
    } else if (op == "lqr" || op == "lqrm") {
        gg::Mat a = read_mat(in, n, n), b = read_mat(in, n, m), q, r;
        if (op == "lqr") {
            q = gg::cost_matrix(read_vec(in, n));
            r = gg::cost_matrix(read_vec(in, m));
        } else {
            q = read_mat(in, n, n);
            r = read_mat(in, m, m);
        }
        double dt = 0, delay = 0;
        in >> dt;
        if (op == "lqr") {
            in >> delay;
        }
        if (in.fail()) {
            return print_err("malformed case");
        }
        gg::Mat ad, bd, k, s, kc;
        gg::discretize_ab(a, b, dt, &ad, &bd);
        gg::DareError e = gg::lqr_gain(ad, bd, q, r, &k, &s);
        if (e != gg::DareError::None) {
            print_err(gg::dare_error_text(e));
            return;
        }
        std::string why = gg::latency_compensate(ad, bd, k, dt, delay, &kc);
        why.empty() ? print_ok(kc, &s) : print_err(why);
    } else if (op == "kalman") {
        gg::Mat a = read_mat(in, n, n), c = read_mat(in, m, n);
        Eigen::VectorXd sx = read_vec(in, n), sy = read_vec(in, m);
        double dt = 0;
        in >> dt;
        if (in.fail()) {
            return print_err("malformed case");
        }
        gg::Mat ad, qd, k, p;
        gg::discretize_aq(a, gg::cov_matrix(sx), dt, &ad, &qd);
        gg::DareError e =
            gg::kalman_gain(ad, c, qd, gg::discretize_r(gg::cov_matrix(sy), dt), &k, &p);
        e == gg::DareError::None ? print_ok(k, &p) : print_err(gg::dare_error_text(e));
    } else if (op == "latency") {
        gg::Mat ad = read_mat(in, n, n), bd = read_mat(in, n, m), k = read_mat(in, m, n), kc;
        double dt = 0, delay = 0;
        in >> dt >> delay;
        if (in.fail()) {
            return print_err("malformed case");
        }
        std::string why = gg::latency_compensate(ad, bd, k, dt, delay, &kc);
        why.empty() ? print_ok(kc) : print_err(why);
    } else {
        print_err("unknown op '" + op + "'");
    }
}

} // namespace

int main() {
    std::string line;
    while (std::getline(std::cin, line)) {
        if (!line.empty()) {
            run(line);
        }
    }
    return 0;
}
