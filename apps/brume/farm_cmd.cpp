// brume farm: a sequence rendered on Slurm (docs/farm.md). `submit` writes three sbatch scripts into a job
// folder and submits them: a first pass over the sequence (its box and chosen medium, one task), an array of
// frames x tiles that depends on it, and an array of merges, one per frame, that depends on every render
// task. `status` reads the queue (squeue) and the folder: a task is done when its part exists, queued or
// running while squeue lists it, and failed otherwise. `resubmit` submits the failed tasks alone, and the
// merges of their frames after them. Everything is in the folder, so any login node with the shared
// filesystem can ask.
#include "brume/core/error.h"
#include "brume/core/parse.h"
#include "cli.h"
#include "commands.h"
#include "brume/scene/frames.h"

#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace brume {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

const char* kFarmAbout =
    "Render a sequence on a Slurm cluster (docs/farm.md):\n"
    "  brume farm submit SCENE --frames A-B -o OUT [--tiles N] [--partition P] [--dir DIR] [--dry-run] [-- RENDER OPTIONS]\n"
    "  brume farm status [--dir DIR]\n"
    "  brume farm resubmit [--dir DIR]\n"
    "submit writes DIR/prepass.sbatch, DIR/render.sbatch (an array of frames x tiles) and DIR/merge.sbatch (an\n"
    "array of frames, after every render task) and submits them with sbatch; status reads squeue and DIR;\n"
    "resubmit submits the failed tasks alone, then the merges of their frames.\n";

std::string quoted(const std::string& s)
{
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

// Runs a command line through the shell; its standard output, and its exit status in `status`.
std::string run(const std::string& cmd, int& status)
{
    FILE* p = popen((cmd + " 2>&1").c_str(), "r");
    if (!p) throw IoError("cannot run " + cmd);
    std::string out;
    char buf[4096];
    for (size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    const int w = pclose(p);
    status = WIFEXITED(w) ? WEXITSTATUS(w) : 1;
    while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
    return out;
}

// sbatch --parsable: the job id (before any ";cluster").
std::string sbatch(const std::string& args, bool dryRun)
{
    const std::string cmd = "sbatch --parsable " + args;
    if (dryRun) {
        std::printf("%s\n", cmd.c_str());
        return "DRYRUN";
    }
    int status = 0;
    const std::string out = run(cmd, status);
    if (status != 0) throw IoError("sbatch failed: " + out.substr(0, out.find('\n')));
    const std::string id = out.substr(out.rfind('\n') == std::string::npos ? 0 : out.rfind('\n') + 1);
    return id.substr(0, id.find(';'));
}

struct Job {
    fs::path dir;
    std::string scene, output, brume;
    int first = 0, last = 0, tiles = 1;
    std::vector<std::string> renderArgs;
    json submissions = json::array();  // {"prepass", "render", "merge", "tasks", "frames"} per submission

    int frames() const { return last - first + 1; }
    int tasks() const { return frames() * tiles; }
    // One tile: the task writes the frame itself, and there is no merge.
    fs::path part(int frame, int tile) const
    {
        if (tiles == 1) return frameFile(output, frame);
        char t[32];
        std::snprintf(t, sizeof t, "tile%03d", tile);
        return dir / "parts" / t / fs::path(frameFile("######.exr", frame));
    }
    fs::path state() const { return dir / "farm.json"; }

    void save() const
    {
        json j{{"scene", scene}, {"output", output}, {"brume", brume}, {"frames", {first, last}}, {"tiles", tiles},
               {"render_args", renderArgs}, {"submissions", submissions}};
        const fs::path tmp = dir / "farm.json.tmp";
        {
            std::ofstream out(tmp);
            out << j.dump(1) << "\n";
            if (!out) throw IoError(tmp.string() + ": cannot write");
        }
        fs::rename(tmp, state());
    }
    static Job load(const fs::path& dir)
    {
        Job job;
        job.dir = fs::absolute(dir);
        std::ifstream in(job.state());
        if (!in) throw IoError((dir / "farm.json").string() + ": no farm job here (brume farm submit makes one)");
        try {
            const json j = json::parse(in);
            job.scene = j.at("scene");
            job.output = j.at("output");
            job.brume = j.at("brume");
            job.first = j.at("frames").at(0);
            job.last = j.at("frames").at(1);
            job.tiles = j.at("tiles");
            job.renderArgs = j.at("render_args").get<std::vector<std::string>>();
            job.submissions = j.at("submissions");
        } catch (const json::exception& e) {
            throw IoError(job.state().string() + ": " + e.what());
        }
        return job;
    }
};

struct SlurmOptions {
    std::string partition, time, account;
    int cpus = 0;
    long memMB = 0;
    std::string headers() const
    {
        std::string h;
        if (!partition.empty()) h += "#SBATCH --partition=" + partition + "\n";
        if (!account.empty()) h += "#SBATCH --account=" + account + "\n";
        if (!time.empty()) h += "#SBATCH --time=" + time + "\n";
        if (cpus > 0) h += "#SBATCH --cpus-per-task=" + std::to_string(cpus) + "\n";
        if (memMB > 0) h += "#SBATCH --mem=" + std::to_string(memMB) + "M\n";
        return h;
    }
};

void writeScript(const fs::path& path, const std::string& text)
{
    std::ofstream out(path);
    out << text;
    if (!out) throw IoError(path.string() + ": cannot write");
    out.close();
    fs::permissions(path, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
}

// The three scripts. Task k of the render array is frame first + k / tiles, tile k % tiles; merge task k is
// frame first + k. Every render is --resume: a task run twice does nothing the second time.
void writeScripts(const Job& job, const SlurmOptions& so)
{
    fs::create_directories(job.dir / "logs");
    for (int t = 0; t < job.tiles; ++t) fs::create_directories(job.part(job.first, t).parent_path());
    const bool tiled = job.tiles > 1;
    std::string common = quoted(job.brume) + " render " + quoted(job.scene) + " --frames " + std::to_string(job.first) + "-" +
                         std::to_string(job.last) + " --sequence-file " + quoted((job.dir / "sequence.json").string());
    for (const std::string& a : job.renderArgs) common += " " + quoted(a);
    const std::string head = "#!/bin/bash\n# Written by brume farm submit (docs/farm.md).\n";
    // The CPUs Slurm gave the task (one unless --cpus asked for more): brume's threads.
    const std::string threads = "threads=${SLURM_CPUS_PER_TASK:-1}\n";
    writeScript(job.dir / "prepass.sbatch",
                head + "#SBATCH --job-name=brume-prepass\n#SBATCH --output=" + (job.dir / "logs" / "prepass-%j.log").string() + "\n" +
                    so.headers() + "set -eu\n" + threads + "exec " + common + " --frame " + std::to_string(job.first) +
                    " --dry-run --threads \"$threads\" -o " + quoted((job.dir / "prepass.exr").string()) + "\n");
    std::string render = head + "#SBATCH --job-name=brume-render\n#SBATCH --output=" + (job.dir / "logs" / "render-%A_%a.log").string() +
                         "\n#SBATCH --array=0-" + std::to_string(job.tasks() - 1) + "\n" + so.headers() + "set -eu\n" + threads +
                         "k=$SLURM_ARRAY_TASK_ID\nframe=$((" + std::to_string(job.first) + " + k / " + std::to_string(job.tiles) +
                         "))\ntile=$((k % " + std::to_string(job.tiles) + "))\n" +
                         (tiled ? "part=" + quoted((job.dir / "parts").string()) + "/$(printf tile%03d \"$tile\")/######.exr\n"
                                : "part=" + quoted(job.output) + "\n") +
                         "exec " + common + " --frame \"$frame\"" +
                         (tiled ? " --tile \"$tile/" + std::to_string(job.tiles) + "\"" : std::string()) +
                         " --resume --quiet --threads \"$threads\" -o \"$part\"\n";
    writeScript(job.dir / "render.sbatch", render);
    if (!tiled) return;  // each task writes its frame
    std::string parts;
    for (int t = 0; t < job.tiles; ++t) {
        char d[32];
        std::snprintf(d, sizeof d, "tile%03d", t);
        parts += " " + quoted((job.dir / "parts" / d / "######.exr").string());
    }
    writeScript(job.dir / "merge.sbatch",
                head + "#SBATCH --job-name=brume-merge\n#SBATCH --output=" + (job.dir / "logs" / "merge-%A_%a.log").string() +
                    "\n#SBATCH --array=0-" + std::to_string(job.frames() - 1) + "\n" + (so.partition.empty() ? "" : "#SBATCH --partition=" + so.partition + "\n") +
                    (so.account.empty() ? "" : "#SBATCH --account=" + so.account + "\n") + "set -eu\nframe=$((" + std::to_string(job.first) +
                    " + SLURM_ARRAY_TASK_ID))\nexec " + quoted(job.brume) + " merge --frame \"$frame\"" + parts + " -o " +
                    quoted(job.output) + "\n");
}

// Slurm's compact array list: "0-3,7,9-10".
std::string arrayList(const std::vector<int>& ids)
{
    std::string s;
    for (size_t i = 0; i < ids.size();) {
        size_t j = i;
        while (j + 1 < ids.size() && ids[j + 1] == ids[j] + 1) ++j;
        s += (s.empty() ? "" : ",") + std::to_string(ids[i]) + (j > i ? "-" + std::to_string(ids[j]) : "");
        i = j + 1;
    }
    return s;
}

// Submits render tasks `tasks` (all: empty list means every one) and the merges of `frames` after them.
void submit(Job& job, const std::vector<int>& tasks, const std::vector<int>& frames, bool prepass, bool dryRun)
{
    json sub;
    std::string dep;
    if (prepass) {
        const std::string p = sbatch(quoted((job.dir / "prepass.sbatch").string()), dryRun);
        sub["prepass"] = p;
        dep = " --dependency=afterok:" + p + " --kill-on-invalid-dep=yes";
    }
    std::string render;
    if (!tasks.empty()) {
        render = sbatch("--array=" + arrayList(tasks) + dep + " " + quoted((job.dir / "render.sbatch").string()), dryRun);
        sub["render"] = render;
        sub["tasks"] = tasks;
    }
    if (!frames.empty()) {
        std::vector<int> idx;
        for (int f : frames) idx.push_back(f - job.first);
        const std::string after = render.empty() ? "" : " --dependency=afterok:" + render + " --kill-on-invalid-dep=yes";
        sub["merge"] = sbatch("--array=" + arrayList(idx) + after + " " + quoted((job.dir / "merge.sbatch").string()), dryRun);
        sub["frames"] = frames;
    }
    job.submissions.push_back(sub);
    if (!dryRun) job.save();
}

// The jobs squeue still lists, as "ID" or "ID_TASK" -> state.
std::map<std::string, std::string> queue(const Job& job)
{
    std::set<std::string> ids;
    for (const json& s : job.submissions)
        for (const char* k : {"prepass", "render", "merge"})
            if (s.contains(k)) ids.insert(s[k].get<std::string>());
    std::map<std::string, std::string> q;
    if (ids.empty()) return q;
    std::string list;
    for (const std::string& id : ids) list += (list.empty() ? "" : ",") + id;
    int status = 0;
    // -r: one line per array task, pending ones too.
    const std::string out = run("squeue -h -r -o '%i %T' -j " + list, status);
    if (status != 0 && out.find("Invalid job id") == std::string::npos) throw IoError("squeue failed: " + out.substr(0, out.find('\n')));
    std::istringstream in(out);
    for (std::string id, st; in >> id >> st;) q[id] = st;
    return q;
}

// Per render task: "done", "queued", "running" or "failed"; per frame: "merged", "queued" (a merge in the
// queue), "waiting" (a part missing, no merge queued) or "failed" (every part there, no merge queued, no
// output).
struct Status {
    std::vector<std::string> task, frame;
    int done = 0, queued = 0, running = 0, failed = 0, mergedFrames = 0, failedMerges = 0;
    bool prepassFailed = false;  // the first pass is neither queued nor written
};

Status status(const Job& job)
{
    const auto q = queue(job);
    Status s;
    s.task.assign(size_t(job.tasks()), "failed");
    // The latest submission that ran a task decides where squeue lists it.
    std::vector<std::string> owner(size_t(job.tasks()));
    for (const json& sub : job.submissions)
        if (sub.contains("render"))
            for (int k : sub["tasks"]) owner[size_t(k)] = sub["render"].get<std::string>();
    bool prepassQueued = false;
    for (const json& sub : job.submissions)
        if (sub.contains("prepass") && q.count(sub["prepass"].get<std::string>())) prepassQueued = true;
    s.prepassFailed = !prepassQueued && !fs::exists(job.dir / "sequence.json");
    for (int k = 0; k < job.tasks(); ++k) {
        std::string& t = s.task[size_t(k)];
        if (fs::exists(job.part(job.first + k / job.tiles, k % job.tiles))) t = "done";
        else if (auto it = q.find(owner[size_t(k)] + "_" + std::to_string(k)); it != q.end()) t = it->second == "RUNNING" ? "running" : "queued";
        else if (q.count(owner[size_t(k)])) t = "queued";  // the array not yet split into tasks
        else if (prepassQueued) t = "queued";
        s.done += t == "done";
        s.queued += t == "queued";
        s.running += t == "running";
        s.failed += t == "failed";
    }
    for (int f = job.first; f <= job.last; ++f) {
        bool queued = false, parts = true;
        for (const json& sub : job.submissions)
            if (sub.contains("merge"))
                for (const json& fr : sub["frames"])
                    if (fr.get<int>() == f) {
                        const std::string m = sub["merge"].get<std::string>();
                        queued = queued || q.count(m) || q.count(m + "_" + std::to_string(f - job.first));
                    }
        for (int t = 0; t < job.tiles; ++t) parts = parts && s.task[size_t((f - job.first) * job.tiles + t)] == "done";
        const std::string st = fs::exists(frameFile(job.output, f)) ? "merged" : queued ? "queued" : parts && job.tiles > 1 ? "failed" : "waiting";
        s.frame.push_back(st);
        s.mergedFrames += st == "merged";
        s.failedMerges += st == "failed";
    }
    return s;
}

int submitCommand(const std::vector<std::string>& args)
{
    std::string scene, frames, output, dir = "farm", brume;
    int tiles = 1;
    bool dryRun = false;
    SlurmOptions so;
    std::vector<std::string> renderArgs;
    std::vector<std::string> own = args;
    for (size_t i = 0; i < own.size(); ++i)
        if (own[i] == "--") {
            renderArgs.assign(own.begin() + ptrdiff_t(i) + 1, own.end());
            own.resize(i);
            break;
        }
    CLI::App app(kFarmAbout, "brume farm submit");
    setUpCommand(app);
    app.add_option("SCENE", scene, "the scene (or volume) to render, on the shared filesystem")->type_name("")->required();
    app.add_option("--frames", frames, "the frames to render")->type_name("A-B")->required();
    app.add_option("-o,--output", output, "each frame's image, .exr, with # or $F for the frame number")->type_name("OUT")->required();
    app.add_option("--tiles", tiles, "parts each frame is rendered in, one task each")->type_name("N")->check(CLI::Range(1, 1024));
    app.add_option("--dir", dir, "the job folder: scripts, parts, logs and farm.json (default ./farm)")->type_name("DIR");
    app.add_option("--partition", so.partition, "Slurm partition for every task")->type_name("P");
    app.add_option("--account", so.account, "Slurm account to charge")->type_name("A");
    app.add_option("--time", so.time, "time limit of a render task (sbatch --time)")->type_name("T");
    app.add_option("--cpus", so.cpus, "CPUs per render task (sbatch --cpus-per-task; brume uses them all)")->type_name("C")->check(CLI::Range(1, 4096));
    app.add_option("--mem", so.memMB, "memory per render task, MB (sbatch --mem)")->type_name("MB")->check(CLI::Range(1L, 1L << 30));
    app.add_option("--brume", brume, "the brume the tasks run (default: this one; on a cluster, a path every node sees)")->type_name("PATH");
    app.add_flag("--dry-run", dryRun, "write the scripts and print the sbatch commands, submit nothing");
    if (!parseCommand(app, "farm submit", own)) return 0;
    Job job;
    const FrameRange range = parseFrames(frames, "farm submit: --frames");
    job.first = range.first;
    job.last = range.last;
    if (output.size() < 4 || output.compare(output.size() - 4, 4, ".exr") != 0) throw UsageError("farm submit: the output must be .exr");
    if (!hasFramePattern(output)) throw UsageError("farm submit: the output needs # or $F for the frame number");
    for (const std::string& a : renderArgs)
        if (a == "--frames" || a == "--tile" || a == "-o" || a == "--output" || a == "--frame" || a == "--turntable" || a == "--error")
            throw UsageError("farm submit: " + a + " is the farm's to set, not a render option to pass");
    const std::string firstFile = hasFramePattern(scene) ? frameFile(scene, job.first) : scene;
    if (!fs::exists(firstFile)) throw IoError(firstFile + ": no such file");
    job.dir = fs::absolute(dir);
    job.scene = fs::absolute(scene).string();
    job.output = fs::absolute(output).string();
    job.brume = brume.empty() ? fs::read_symlink("/proc/self/exe").string() : brume;
    job.tiles = tiles;
    job.renderArgs = renderArgs;
    if (fs::exists(job.dir / "farm.json") && !dryRun)
        throw UsageError("farm submit: " + job.dir.string() + " holds a job already (brume farm status or resubmit; or another --dir)");
    fs::create_directories(job.dir);
    fs::create_directories(fs::path(job.output).parent_path());
    writeScripts(job, so);
    std::vector<int> all, everyFrame;
    for (int k = 0; k < job.tasks(); ++k) all.push_back(k);
    if (job.tiles > 1)
        for (int f = job.first; f <= job.last; ++f) everyFrame.push_back(f);
    submit(job, all, everyFrame, true, dryRun);
    if (!dryRun) {
        const json& s = job.submissions.back();
        std::printf("submitted: prepass %s, render %s (%d tasks: %d frames x %d tiles), %s; brume farm status --dir %s\n",
                    s["prepass"].get<std::string>().c_str(), s["render"].get<std::string>().c_str(), job.tasks(), job.frames(), job.tiles,
                    s.contains("merge") ? ("merge " + s["merge"].get<std::string>() + " (" + std::to_string(job.frames()) + " frames)").c_str()
                                        : "no merge (one tile: each task writes its frame)",
                    dir.c_str());
    }
    return 0;
}

int statusCommand(const std::vector<std::string>& args, bool resubmit)
{
    std::string dir = "farm";
    bool dryRun = false;
    CLI::App app(kFarmAbout, resubmit ? "brume farm resubmit" : "brume farm status");
    setUpCommand(app);
    app.add_option("--dir", dir, "the job folder (default ./farm)")->type_name("DIR");
    if (resubmit) app.add_flag("--dry-run", dryRun, "print the sbatch commands, submit nothing");
    if (!parseCommand(app, resubmit ? "farm resubmit" : "farm status", args)) return 0;
    Job job = Job::load(dir);
    const Status s = status(job);
    if (!resubmit) {
        if (s.prepassFailed) std::printf("prepass: failed (see %s/logs/prepass-*.log): brume farm resubmit --dir %s\n", dir.c_str(), dir.c_str());
        std::printf("render: %d tasks: %d done, %d running, %d queued, %d failed\n", job.tasks(), s.done, s.running, s.queued, s.failed);
        std::printf("frames: %d of %d written, %d merges failed\n", s.mergedFrames, job.frames(), s.failedMerges);
        for (int k = 0; k < job.tasks(); ++k)
            if (s.task[size_t(k)] == "failed")
                std::printf("failed: task %d (frame %d, tile %d/%d): brume farm resubmit --dir %s\n", k, job.first + k / job.tiles,
                            k % job.tiles, job.tiles, dir.c_str());
        for (int f = job.first; f <= job.last; ++f)
            if (s.frame[size_t(f - job.first)] == "failed")
                std::printf("failed: merge of frame %d (see %s/logs/merge-*.log): brume farm resubmit --dir %s\n", f, dir.c_str(), dir.c_str());
        return s.failed || s.failedMerges || s.prepassFailed ? 1 : 0;
    }
    std::vector<int> tasks;
    std::set<int> frames;
    for (int k = 0; k < job.tasks(); ++k)
        if (s.task[size_t(k)] == "failed") {
            tasks.push_back(k);
            if (job.tiles > 1) frames.insert(job.first + k / job.tiles);
        }
    // Frames whose merge failed (or was cancelled with its dependency), and those whose missing parts are
    // resubmitted: merged again after them. A frame whose merge is queued is left to it.
    for (int f = job.first; f <= job.last; ++f) {
        const std::string& st = s.frame[size_t(f - job.first)];
        if (st == "failed" || (st == "waiting" && frames.count(f))) frames.insert(f);
        else if (st != "waiting") frames.erase(f);
    }
    if (tasks.empty() && frames.empty()) {
        std::printf("nothing to resubmit: %d tasks done or in the queue, %d of %d frames merged or queued\n", job.tasks(),
                    job.frames(), job.frames());
        return 0;
    }
    submit(job, tasks, std::vector<int>(frames.begin(), frames.end()), s.prepassFailed && !tasks.empty(), dryRun);
    if (!dryRun)
        std::printf("resubmitted %zu render task(s)%s and %zu merge(s)\n", tasks.size(),
                    tasks.empty() ? "" : (" (" + arrayList(tasks) + ")").c_str(), frames.size());
    return 0;
}

} // namespace

int farmCommand(const std::vector<std::string>& args)
{
    if (args.empty() || args[0] == "--help" || args[0] == "-h") {
        std::fputs(kFarmAbout, stdout);
        if (args.empty()) throw UsageError("farm: expected submit, status or resubmit");
        return 0;
    }
    const std::vector<std::string> rest(args.begin() + 1, args.end());
    if (args[0] == "submit") return submitCommand(rest);
    if (args[0] == "status") return statusCommand(rest, false);
    if (args[0] == "resubmit") return statusCommand(rest, true);
    throw UsageError("farm: unknown subcommand '" + args[0] + "' (submit, status or resubmit)");
}

} // namespace brume
