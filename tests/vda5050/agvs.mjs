// Independent virtual VDA 5050 2.0.0 AGVs for the VDA 5050 bridge tests: each AGV is an
// `AgvController` of the npm package vda-5050-lib (1.4.0, MIT, pinned in package-lock.json beside
// this file) driving a `VirtualAgvAdapter`, connected to an MQTT broker. None of the robot logic is
// Baton's: order validation, driving along edges, pick/drop, pause, cancelOrder and the state,
// connection and visualization messages all come from the library.
//
// Usage (after `npm ci --prefix tests/vda5050`):
//   node tests/vda5050/agvs.mjs CONFIG.json        (or the JSON itself as the argument)
// with CONFIG
//   { "broker": "mqtt://127.0.0.1:PORT", "interfaceName": "uagv", "manufacturer": "baton",
//     "timeLapse": 10, "stateInterval": 1000,
//     "agvs": [ { "serialNumber": "r1", "x": 0, "y": 0, "theta": 0, "mapId": "map", "speed": 1.5 } ] }
// Top-level keys (defaults in brackets), each of which an AGV entry may override:
//   interfaceName ["uagv"], manufacturer ["baton"], timeLapse [1] (simulated seconds per real
//   second, for driving and action durations alike), stateInterval [1000] (ms: state is published
//   on every event and at the latest after this long; the library's default is 30000),
//   visualizationInterval [1000] (ms, 0 = none), speed [2] (m/s of simulated time; an edge's
//   maxSpeed caps it), mapId ["map"], adapterOptions [{}] (any other VirtualAgvAdapterOptions,
//   e.g. agvNormalDeviationXyTolerance, initialBatteryCharge), factsheet [true] (true: a factsheet
//   built from this config, answered on the instant action factsheetRequest; false: the library's
//   own empty one, header fields only; an object: merged over the built one, key by key),
//   publishFactsheet [false] (also publish that factsheet, retained, at start), startTimeout
//   [10000] (ms to keep retrying a refused connection while the broker starts); top level only:
//   transport [{}] (more MqttTransportOptions of the library, e.g. username, password, tlsOptions).
// Per AGV: serialNumber (required; A-Z a-z 0-9 _ . : -), x, y, theta [0], lastNodeId [""].
//
// Prints `READY <serialNumber>` on stdout for each AGV once it is connected and has published its
// first state. SIGTERM/SIGINT: every AGV publishes connection OFFLINE (retained) and disconnects,
// then the process exits 0. Killed hard (SIGKILL) the broker publishes each AGV's last will,
// connection CONNECTIONBROKEN (retained). Errors go to stderr; DEBUG=vda-5050:* shows the
// library's own trace. What the library does with orders, updates, cancels and pauses: README.md.
import { readFileSync } from "node:fs";
import lib from "vda-5050-lib";

const { AgvController, VirtualAgvAdapter, Topic } = lib;

function fail(message) {
    process.stderr.write(`agvs.mjs: ${message}\n`);
    process.exit(2);
}

function loadConfig(arg) {
    if (!arg) fail("usage: node agvs.mjs CONFIG.json | '<config JSON>'");
    try {
        return JSON.parse(arg.trim().startsWith("{") ? arg : readFileSync(arg, "utf8"));
    } catch (e) {
        fail(`cannot read the configuration ${arg.length > 80 ? arg.slice(0, 80) + "..." : arg}: ${e.message}`);
    }
}

const config = loadConfig(process.argv[2]);
if (typeof config.broker !== "string" || !/^mqtts?:\/\//.test(config.broker)) {
    fail('"broker" must be an mqtt:// or mqtts:// URL');
}
if (!Array.isArray(config.agvs) || config.agvs.length === 0) fail('"agvs" must be a non-empty array');

/** A setting for one AGV: its own entry first, then the top level, then the default. */
function setting(agv, key, fallback) {
    return agv[key] ?? config[key] ?? fallback;
}

/** A factsheet (VDA 5050 2.0.0) saying what this virtual AGV is: one load of type EPAL at a time. */
function buildFactsheet(agv) {
    const speed = setting(agv, "speed", 2);
    const actions = [
        ["pick", ["NODE"], true], ["drop", ["NODE"], true], ["noop", ["INSTANT", "NODE", "EDGE"], false],
        ["initPosition", ["INSTANT", "NODE"], false], ["startPause", ["INSTANT"], false],
        ["stopPause", ["INSTANT"], false], ["startCharging", ["INSTANT", "NODE"], false],
        ["stopCharging", ["INSTANT", "NODE"], false], ["cancelOrder", ["INSTANT"], false],
        ["stateRequest", ["INSTANT"], false], ["factsheetRequest", ["INSTANT"], false],
    ].map(([actionType, actionScopes, load]) => ({
        actionType,
        actionScopes,
        ...(load ? {
            actionParameters: [
                { key: "stationType", valueDataType: "STRING", description: "must start with 'floor'" },
                { key: "loadType", valueDataType: "STRING", description: "must be 'EPAL'" },
                { key: "duration", valueDataType: "NUMBER", description: "seconds RUNNING (default 5), after 1 s INITIALIZING", isOptional: true },
            ],
        } : {}),
    }));
    const built = {
        typeSpecification: {
            seriesName: "vda-5050-lib VirtualAgvAdapter",
            seriesDescription: "virtual AGV of vda-5050-lib 1.4.0 (tests/vda5050/agvs.mjs)",
            agvKinematic: "OMNI",
            agvClass: "CARRIER",
            maxLoadMass: 20,
            localizationTypes: ["NATURAL"],
            navigationTypes: ["AUTONOMOUS"],
        },
        physicalParameters: {
            speedMin: 0, speedMax: speed, accelerationMax: 1000, decelerationMax: 1000,
            heightMax: 1, width: 1, length: 1,
        },
        protocolLimits: {
            maxStringLens: {},
            maxArrayLens: {},
            timing: { minOrderInterval: 0, minStateInterval: setting(agv, "stateInterval", 1000) / 1000 },
        },
        protocolFeatures: {
            optionalParameters: [{ parameter: "order.nodes.nodePosition", support: "REQUIRED", description: "on every node but the first" }],
            agvActions: actions,
        },
        agvGeometry: {},
        loadSpecification: {
            loadPositions: ["default"],
            loadSets: [{ setName: "DEFAULT", loadType: "EPAL", loadPositions: ["default"], maxWeigth: 20 }],
        },
    };
    const override = setting(agv, "factsheet", true);
    return typeof override === "object" && override !== null ? { ...built, ...override } : built;
}

/** An AgvController that tells, once, when its first state message went out. */
class ReportingAgvController extends AgvController {
    constructor(onFirstState, ...args) {
        super(...args);
        this._onFirstState = onFirstState;
    }

    async publish(topic, object, options) {
        const published = await super.publish(topic, object, options);
        if (topic === Topic.State && published !== undefined && this._onFirstState) {
            const onFirstState = this._onFirstState;
            this._onFirstState = undefined;
            onFirstState();
        }
        return published;
    }
}

const controllers = [];
let stopping = false;

function createController(agv, onFirstState) {
    return new ReportingAgvController(
        onFirstState,
        { manufacturer: setting(agv, "manufacturer", "baton"), serialNumber: agv.serialNumber },
        {
            interfaceName: setting(agv, "interfaceName", "uagv"),
            vdaVersion: "2.0.0",
            transport: { brokerUrl: config.broker, ...(config.transport ?? {}) },
        },
        {
            agvAdapterType: VirtualAgvAdapter,
            publishStateInterval: setting(agv, "stateInterval", 1000),
            publishVisualizationInterval: setting(agv, "visualizationInterval", 1000),
        },
        {
            ...setting(agv, "adapterOptions", {}),
            initialPosition: {
                mapId: setting(agv, "mapId", "map"),
                x: agv.x ?? 0,
                y: agv.y ?? 0,
                theta: agv.theta ?? 0,
                lastNodeId: agv.lastNodeId ?? "",
            },
            vehicleSpeed: setting(agv, "speed", 2),
            timeLapse: setting(agv, "timeLapse", 1),
        },
    );
}

async function startAgv(agv) {
    if (typeof agv.serialNumber !== "string" || agv.serialNumber === "") {
        throw new Error(`an AGV without a serialNumber: ${JSON.stringify(agv)}`);
    }
    // The broker may still be starting: retry a refused connection until startTimeout (ms) is up.
    const giveUpAt = Date.now() + setting(agv, "startTimeout", 10000);
    let controller, firstStatePublished;
    for (;;) {
        let firstState;
        firstStatePublished = new Promise(resolve => { firstState = resolve; });
        controller = createController(agv, firstState);
        try {
            await controller.start();
            break;
        } catch (e) {
            if (stopping || Date.now() >= giveUpAt) throw e;
            await new Promise(resolve => setTimeout(resolve, 200));
        }
    }
    controllers.push(controller);
    await firstStatePublished;
    if (setting(agv, "factsheet", true) !== false) {
        // The adapter sets an empty factsheet when it attaches, before the first state.
        controller.updateFactsheet(buildFactsheet(agv));
        if (setting(agv, "publishFactsheet", false)) {
            await controller.publish(Topic.Factsheet, controller._currentFactsheet, { retainMessage: true });
        }
    }
    process.stdout.write(`READY ${agv.serialNumber}\n`);
}

async function stopAll(signal) {
    if (stopping) return;
    stopping = true;
    const timer = setTimeout(() => {
        process.stderr.write(`agvs.mjs: stopping took too long after ${signal}\n`);
        process.exit(1);
    }, 5000);
    await Promise.allSettled(controllers.map(c => c.stop()));
    clearTimeout(timer);
    process.exit(0);
}
process.on("SIGTERM", () => stopAll("SIGTERM"));
process.on("SIGINT", () => stopAll("SIGINT"));
// Keep the robots running through an error in one message's handling; report it.
process.on("unhandledRejection", reason => {
    process.stderr.write(`agvs.mjs: unhandled rejection: ${reason?.stack ?? reason}\n`);
});
process.on("uncaughtException", error => {
    process.stderr.write(`agvs.mjs: uncaught exception: ${error?.stack ?? error}\n`);
});

try {
    await Promise.all(config.agvs.map(startAgv));
} catch (e) {
    process.stderr.write(`agvs.mjs: cannot start: ${e?.stack ?? e}\n`);
    await Promise.allSettled(controllers.map(c => c.stop()));
    process.exit(1);
}
