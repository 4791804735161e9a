// bench_wpilib - WPILib's C++ LinearSystemLoop<1,1,1> doing what one firmware control
// step does (SetNextR, Correct, Predict(dt), U), on the plant and tuning of a gaingen
// JSON, for instruction counting under callgrind:  bench_wpilib G.json HZ STEPS
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <frc/controller/LinearQuadraticRegulator.h>
#include <frc/estimator/KalmanFilter.h>
#include <frc/system/LinearSystem.h>
#include <frc/system/LinearSystemLoop.h>
#include <nlohmann/json.hpp>
#include <units/time.h>
#include <units/voltage.h>

#include "bench_inputs.h"

int main(int argc, char **argv) {
    if (argc != 4) {
        std::fprintf(stderr, "usage: bench_wpilib G.json HZ STEPS\n");
        return 2;
    }
    std::ifstream f(argv[1]);
    std::stringstream ss;
    ss << f.rdbuf();
    const auto js = nlohmann::json::parse(ss.str());
    const auto &rt = js.at("rates").at(argv[2]);
    const double dt = rt.at("dt").get<double>();
    const auto &in = js.at("inputs");
    const long steps = std::atol(argv[3]);

    frc::Matrixd<1, 1> A{js.at("A")[0][0].get<double>()};
    frc::Matrixd<1, 1> B{js.at("B")[0][0].get<double>()};
    frc::Matrixd<1, 1> C{1.0};
    frc::Matrixd<1, 1> D{0.0};
    frc::LinearSystem<1, 1, 1> plant{A, B, C, D};
    frc::KalmanFilter<1, 1, 1> kf{plant,
                                  {in.at("model_std").get<double>()},
                                  {in.at("meas_std").get<double>()},
                                  units::second_t{dt}};
    frc::LinearQuadraticRegulator<1, 1> lqr{
        plant, {in.at("qelms").get<double>()}, {in.at("relms").get<double>()}, units::second_t{dt}};
    frc::LinearSystemLoop<1, 1, 1> loop{
        plant, lqr, kf, units::volt_t{in.at("max_voltage").get<double>()}, units::second_t{dt}};
    bench_inputs bi;
    bench_inputs_init(&bi, 400.0);
    double sink = 0.0;
    for (long k = 0; k < steps; ++k) {
        const unsigned i = static_cast<unsigned>(k) & (BENCH_N - 1u);
        loop.SetNextR(frc::Vectord<1>{bi.r[i]});
        loop.Correct(frc::Vectord<1>{bi.y[i]});
        loop.Predict(units::second_t{dt});
        sink += loop.U(0);
    }
    std::printf("%.17g\n", sink);
    return 0;
}
