// The `i2a` command-line tool: one function per sub-command, each in its own
// file, each returning the process exit code (0 ok, 1 failure with a one-line
// message on stderr, 2 usage error).
#pragma once

namespace i2a::cli {

int inspect_main(int argc, char** argv);   // i2a inspect POLICY
int synth_main(int argc, char** argv);     // i2a synth --config paper|small --seed N -o POLICY
int infer_main(int argc, char** argv);     // i2a infer --policy POLICY --inputs DIR --out DIR [...]
int goal_main(int argc, char** argv);      // i2a goal --rgb F --depth F ... --out DIR (imagined goal, T_obj)
int register_main(int argc, char** argv);  // i2a register --source A.ply --target B.ply --out T.txt
int check_main(int argc, char** argv);     // i2a check --scene CLOUD --q0 Q.txt --chunk CHUNK.npy [...]
int rt_bench_main(int argc, char** argv);  // i2a rt-bench --duration S [--load] [--policy P] [--json FILE]
int move_main(int argc, char** argv);      // i2a move --to q1,..,q7 [--target sim|franka] [...]
int bench_main(int argc, char** argv);     // i2a bench [--policy POLICY] [--threads 1|2] [--json FILE]
int demo_main(int argc, char** argv);      // i2a demo [--out DIR] [--episodes N] [--scene generated|rlbench] [...]
int replay_main(int argc, char** argv);    // i2a replay LOG: re-run a flight-recorder log, bit for bit

}  // namespace i2a::cli
