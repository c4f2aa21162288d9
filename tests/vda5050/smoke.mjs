// Self-check of the VDA 5050 test rig, without Baton: starts Mosquitto on a free loopback port,
// one virtual AGV (agvs.mjs), sends it a three-node VDA 5050 2.0.0 order with a pick and a drop,
// and checks its state messages (both actions FINISHED, a load aboard between them, the last node,
// standing still), then stops it with SIGTERM and checks the retained connection OFFLINE.
//   node tests/vda5050/smoke.mjs        (MOSQUITTO=/path/to/mosquitto to use another broker binary)
// Exits 0 when all is as expected, 1 otherwise; the AGV's and the broker's output go to stderr.
import { spawn } from "node:child_process";
import { mkdtempSync, rmSync, writeFileSync } from "node:fs";
import { createServer } from "node:net";
import { tmpdir } from "node:os";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";
import mqtt from "mqtt";

const here = dirname(fileURLToPath(import.meta.url));
const deadline = (ms, what) => new Promise((_, reject) => setTimeout(() => reject(new Error(`timed out: ${what}`)), ms).unref());

function freePort() {
    return new Promise((resolve, reject) => {
        const server = createServer();
        server.once("error", reject);
        server.listen(0, "127.0.0.1", () => {
            const { port } = server.address();
            server.close(() => resolve(port));
        });
    });
}

function waitForLine(child, pattern, what) {
    return Promise.race([
        new Promise(resolve => {
            let buffered = "";
            child.stdout.on("data", chunk => {
                buffered += chunk;
                if (pattern.test(buffered)) resolve();
            });
        }),
        deadline(10000, what),
    ]);
}

const dir = mkdtempSync(join(tmpdir(), "baton-vda5050-smoke-"));
const children = [];
let client;
const checks = [];
function check(name, ok, detail = "") {
    checks.push(ok);
    console.log(`${ok ? "ok" : "FAILED"}: ${name}${detail ? ` (${detail})` : ""}`);
}

try {
    const port = await freePort();
    const conf = join(dir, "mosquitto.conf");
    writeFileSync(conf, `listener ${port} 127.0.0.1\nallow_anonymous true\npersistence false\nlog_type error\nlog_type warning\n`);
    const broker = spawn(process.env.MOSQUITTO ?? "/usr/sbin/mosquitto", ["-c", conf], { stdio: ["ignore", "pipe", "inherit"] });
    children.push(broker);
    broker.stdout.pipe(process.stderr);
    const url = `mqtt://127.0.0.1:${port}`;
    // Mosquitto takes a moment to listen: retry the connection.
    client = mqtt.connect(url, { reconnectPeriod: 100, connectTimeout: 2000 });
    await Promise.race([new Promise(resolve => client.once("connect", resolve)), deadline(10000, "broker up")]);

    const states = [];
    const connection = [];
    client.on("message", (topic, payload) => {
        const msg = JSON.parse(payload.toString());
        if (topic.endsWith("/state")) states.push(msg);
        if (topic.endsWith("/connection")) connection.push(msg);
    });
    await new Promise(resolve => client.subscribe("uagv/v2/smoke/r1/+", resolve));

    const config = {
        broker: url, interfaceName: "uagv", manufacturer: "smoke", timeLapse: 10, stateInterval: 500,
        agvs: [{ serialNumber: "r1", x: 0, y: 0, theta: 0, mapId: "m", speed: 2, lastNodeId: "n1" }],
    };
    const agv = spawn(process.execPath, [join(here, "agvs.mjs"), JSON.stringify(config)], { stdio: ["ignore", "pipe", "inherit"] });
    children.push(agv);
    await waitForLine(agv, /^READY r1$/m, "READY r1");
    // READY means the first state went out to the broker; an observer gets it a moment later.
    await Promise.race([
        new Promise(resolve => { const t = setInterval(() => { if (states.length) { clearInterval(t); resolve(); } }, 10); }),
        deadline(2000, "first state"),
    ]);
    check("first state at the initial node", states[0].lastNodeId === "n1" && states[0].orderId === "", states[0].lastNodeId);

    const params = [{ key: "stationType", value: "floor" }, { key: "loadType", value: "EPAL" }, { key: "loadId", value: "item-1" }];
    const node = (nodeId, sequenceId, x, y, actions = []) => ({
        nodeId, sequenceId, released: true, actions, nodePosition: { x, y, theta: 0, mapId: "m" },
    });
    const order = {
        headerId: 0, timestamp: new Date().toISOString(), version: "2.0.0", manufacturer: "smoke", serialNumber: "r1",
        orderId: "smoke-1", orderUpdateId: 0,
        nodes: [
            node("n1", 0, 0, 0),
            node("n2", 2, 10, 0, [{ actionType: "pick", actionId: "pick-1", blockingType: "HARD", actionParameters: params }]),
            node("n3", 4, 10, 10, [{ actionType: "drop", actionId: "drop-1", blockingType: "HARD", actionParameters: params }]),
        ],
        edges: [
            { edgeId: "e1", sequenceId: 1, released: true, startNodeId: "n1", endNodeId: "n2", actions: [] },
            { edgeId: "e2", sequenceId: 3, released: true, startNodeId: "n2", endNodeId: "n3", actions: [] },
        ],
    };
    client.publish("uagv/v2/smoke/r1/order", JSON.stringify(order));

    const finished = s => ["pick-1", "drop-1"].every(id => s.actionStates.some(a => a.actionId === id && a.actionStatus === "FINISHED"));
    await Promise.race([
        new Promise(resolve => {
            const timer = setInterval(() => {
                const s = states[states.length - 1];
                if (s && finished(s) && !s.driving) { clearInterval(timer); resolve(); }
            }, 50);
        }),
        deadline(20000, "pick and drop FINISHED"),
    ]);
    const last = states[states.length - 1];
    check("order accepted", states.some(s => s.orderId === "smoke-1") && last.errors.length === 0, JSON.stringify(last.errors));
    check("a load aboard between pick and drop", states.some(s => s.loads?.length === 1));
    check("ends at n3 with no load", last.lastNodeId === "n3" && last.lastNodeSequenceId === 4 && last.loads.length === 0
        && last.nodeStates.length === 0 && last.edgeStates.length === 0);
    check("agvPosition at n3", Math.abs(last.agvPosition.x - 10) < 1e-6 && Math.abs(last.agvPosition.y - 10) < 1e-6);

    const exited = new Promise(resolve => agv.once("exit", code => resolve(code)));
    agv.kill("SIGTERM");
    const code = await Promise.race([exited, deadline(10000, "AGV exit")]);
    check("exit 0 on SIGTERM", code === 0, `code ${code}`);
    const retained = await new Promise(resolve => {
        const probe = mqtt.connect(url);
        probe.on("message", (topic, payload) => { resolve(JSON.parse(payload.toString())); probe.end(); });
        probe.subscribe("uagv/v2/smoke/r1/connection");
    });
    check("retained connection OFFLINE", retained.connectionState === "OFFLINE", retained.connectionState);
} catch (e) {
    check("rig ran", false, e.message);
} finally {
    client?.end(true);
    for (const child of children) if (child.exitCode === null) child.kill("SIGTERM");
    rmSync(dir, { recursive: true, force: true });
}
const failed = checks.filter(ok => !ok).length;
console.log(`smoke: ${checks.length - failed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
