#!/usr/bin/env python3
"""Structural check of deploy/k8s/ without a cluster.

Parses every manifest with PyYAML (Debian's python3-yaml) and checks what a
wrong edit would silently break: the Deployment's selector matches its pod
labels and the Service's selector; the Service's targetPort names a
container port; replicas >= 2; startup, liveness and readiness probes are
HTTP GETs of /v1/health on that port; resources have requests and limits;
the pod and container run as non-root with a read-only root file system,
no privilege escalation and every capability dropped; the SQLite cache
path (--db) lies in a mounted emptyDir; /tmp is writable; the daemon binds
0.0.0.0; the body limit matches deploy/nginx/gaitpredict.conf; and the
kustomization lists every manifest. Not checked: the Kubernetes schema
itself (no cluster or offline schema here) beyond what `kubectl kustomize`
does when the test finds kubectl.

Prints one line per failed check; exit status 1 if any failed.
"""
import os
import re
import sys

import yaml

K8S = sys.argv[1] if len(sys.argv) > 1 else "deploy/k8s"
NGINX = sys.argv[2] if len(sys.argv) > 2 else "deploy/nginx/gaitpredict.conf"
errors = []


def check(cond, msg):
    if not cond:
        errors.append(msg)
    return cond


docs = {}
files = sorted(f for f in os.listdir(K8S) if f.endswith((".yaml", ".yml")))
for f in files:
    with open(os.path.join(K8S, f), encoding="utf-8") as fh:
        for d in yaml.safe_load_all(fh):
            if d is None:
                continue
            check(isinstance(d, dict) and "kind" in d and "apiVersion" in d,
                  f"{f}: a document without kind/apiVersion")
            docs.setdefault(d.get("kind"), []).append((f, d))

kust = docs.get("Kustomization", [])
if check(len(kust) == 1, "one kustomization.yaml expected"):
    listed = set(kust[0][1].get("resources", []))
    others = {f for f in files if f != kust[0][0]}
    check(listed == others, f"kustomization resources {sorted(listed)} != manifests {sorted(others)}")

deps = docs.get("Deployment", [])
svcs = docs.get("Service", [])
check(len(deps) == 1, "exactly one Deployment expected")
check(len(svcs) == 1, "exactly one Service expected")
if not (deps and svcs):
    print("\n".join(errors))
    sys.exit(1)

dep = deps[0][1]
spec = dep["spec"]
pod = spec["template"]
plabels = pod["metadata"].get("labels", {})
check(dep.get("apiVersion") == "apps/v1", "Deployment apiVersion must be apps/v1")
check(isinstance(spec.get("replicas"), int) and spec["replicas"] >= 2, "replicas must be >= 2")
sel = spec.get("selector", {}).get("matchLabels", {})
check(sel and all(plabels.get(k) == v for k, v in sel.items()),
      "Deployment selector does not match the pod template labels")

pspec = pod["spec"]
psc = pspec.get("securityContext", {})
check(psc.get("runAsNonRoot") is True, "pod securityContext.runAsNonRoot must be true")
check(isinstance(psc.get("runAsUser"), int) and psc["runAsUser"] > 0, "pod runAsUser must be > 0")
check(psc.get("seccompProfile", {}).get("type") == "RuntimeDefault", "pod seccompProfile RuntimeDefault")
check(pspec.get("automountServiceAccountToken") is False, "automountServiceAccountToken must be false")

containers = pspec.get("containers", [])
check(len(containers) == 1, "one container expected")
c = containers[0]
ports = {p.get("name"): p.get("containerPort") for p in c.get("ports", [])}
check(ports.get("http") == 8080, "container port 'http' must be 8080 (the image's EXPOSE)")

for probe in ("startupProbe", "livenessProbe", "readinessProbe"):
    p = c.get(probe)
    if check(p is not None, f"{probe} missing"):
        g = p.get("httpGet", {})
        check(g.get("path") == "/v1/health", f"{probe} must GET /v1/health")
        check(g.get("port") in ("http", 8080), f"{probe} must use the http port")

res = c.get("resources", {})
for kind in ("requests", "limits"):
    for r in ("cpu", "memory"):
        check(r in res.get(kind, {}), f"resources.{kind}.{r} missing")

csc = c.get("securityContext", {})
check(csc.get("readOnlyRootFilesystem") is True, "readOnlyRootFilesystem must be true")
check(csc.get("allowPrivilegeEscalation") is False, "allowPrivilegeEscalation must be false")
check(csc.get("runAsNonRoot", psc.get("runAsNonRoot")) is True, "container must run as non-root")
check(csc.get("privileged", False) is False, "container must not be privileged")
check("ALL" in csc.get("capabilities", {}).get("drop", []), "capabilities.drop must contain ALL")

args = [str(a) for a in c.get("args", [])]
env = {e["name"]: str(e.get("value")) for e in c.get("env", [])}


def flag(name, envname):
    for i, a in enumerate(args):
        if a == "--" + name and i + 1 < len(args):
            return args[i + 1]
        if a.startswith("--" + name + "="):
            return a.split("=", 1)[1]
    return env.get(envname)


check(flag("bind", "GAITPREDICT_BIND") == "0.0.0.0", "the daemon must bind 0.0.0.0 in a pod")
check(flag("port", "GAITPREDICT_PORT") in (None, "8080"), "the daemon port must be 8080")
db = flag("db", "GAITPREDICT_DB")
vols = {v["name"]: v for v in pspec.get("volumes", [])}
mounts = {m["mountPath"].rstrip("/"): m["name"] for m in c.get("volumeMounts", [])}
if check(db is not None, "--db (the SQLite cache path) must be set"):
    d = os.path.dirname(db)
    check(d in mounts and "emptyDir" in vols.get(mounts[d], {}),
          f"the cache directory {d} must be an emptyDir mount")
check("/tmp" in mounts, "/tmp must be a writable mount (read-only root)")
for m in c.get("volumeMounts", []):
    check(m["name"] in vols, f"volumeMount {m['name']} has no volume")

with open(NGINX, encoding="utf-8") as fh:
    m = re.search(r"client_max_body_size\s+(\d+)([kKmM]?);", fh.read())
if check(m is not None, "client_max_body_size not found in the nginx config"):
    n = int(m.group(1)) * {"": 1, "k": 1024, "m": 1024 * 1024}[m.group(2).lower()]
    check(flag("max-body-bytes", "GAITPREDICT_MAX_BODY_BYTES") == str(n),
          f"GAITPREDICT_MAX_BODY_BYTES must equal nginx client_max_body_size ({n})")

svc = svcs[0][1]
ssel = svc["spec"].get("selector", {})
check(ssel and all(plabels.get(k) == v for k, v in ssel.items()),
      "Service selector does not match the pod labels")
for p in svc["spec"].get("ports", []):
    tp = p.get("targetPort")
    check(tp in ports or tp in ports.values(), f"Service targetPort {tp} is not a container port")

for f, pdb in docs.get("PodDisruptionBudget", []):
    psel = pdb["spec"].get("selector", {}).get("matchLabels", {})
    check(psel and all(plabels.get(k) == v for k, v in psel.items()),
          f"{f}: PodDisruptionBudget selector does not match the pod labels")
    check(pdb["spec"].get("minAvailable", 0) < spec["replicas"],
          f"{f}: minAvailable must be below replicas, or drains block")

for e in errors:
    print("check_k8s: " + e)
sys.exit(1 if errors else 0)
