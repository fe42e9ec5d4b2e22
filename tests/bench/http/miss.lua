-- wrk script for cache misses: every request asks for a prediction that no
-- earlier request asked for. Each wrk thread has its own leg length; within
-- a thread body_mass_kg steps by 1 g from 30.001 kg, giving 219,999 distinct
-- inputs per thread before it wraps (far more than a 10 s run sends).
-- The daemon keys its cache on the canonical inputs (full double precision),
-- so each is a miss; bench_http.sh checks that with /metrics.
local counter = 1
local threads = {}

function setup(thread)
   thread:set("tid", #threads + 1)
   table.insert(threads, thread)
end

function init(args)
   leg = string.format("%.2f", 0.80 + 0.01 * (tid or 1))
   counter = 1
end

function request()
   local mass = 30 + counter * 0.001
   counter = counter + 1
   if counter >= 220000 then counter = 1 end
   local path = string.format(
      "/v1/predictions?leg_length_m=%s&body_mass_kg=%.3f&cadence_steps_per_min=112", leg, mass)
   return wrk.format("GET", path)
end
