#!/usr/bin/env bash
# Runs lcm-spy with the uwbsim message types, so that it decodes them.
#   scripts/telemetry/lcm_spy.sh [LCM_URL]      (default: LCM's default udpm:// URL)
# Needs Debian liblcm-bin (lcm-gen), liblcm-java (lcm.jar, lcm-spy's classes) and a JDK (javac, jar).
# The Java types are generated from lcm/*.lcm and compiled into build/lcm_spy/uwbsim_lcm.jar.
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
out=$repo/build/lcm_spy
jar=$out/uwbsim_lcm.jar
lcm_jar=/usr/share/java/lcm.jar
for tool in lcm-gen java javac jar; do
  command -v "$tool" >/dev/null || { echo "lcm_spy.sh: $tool not found (apt-get install liblcm-bin liblcm-java default-jdk-headless)" >&2; exit 2; }
done
[[ -f $lcm_jar ]] || { echo "lcm_spy.sh: $lcm_jar not found (apt-get install liblcm-java)" >&2; exit 2; }
if [[ ! -f $jar ]] || [[ -n $(find "$repo/lcm" -name '*.lcm' -newer "$jar") ]]; then
  rm -rf "$out/java" "$out/classes"
  mkdir -p "$out/java" "$out/classes"
  lcm-gen --java --jpath "$out/java" "$repo"/lcm/*.lcm
  javac -nowarn -cp "$lcm_jar" -d "$out/classes" "$out"/java/uwbsim/*.java
  jar cf "$jar" -C "$out/classes" .
fi
# Debian 12's /usr/bin/lcm-spy passes -Xincgc, which Java >= 9 refuses; start the same class directly.
cp=$jar:$lcm_jar
[[ -f /usr/share/java/jchart2d.jar ]] && cp=$cp:/usr/share/java/jchart2d.jar
exec java -Djava.net.preferIPv4Stack=true -Xmx128m -cp "$cp" lcm.spy.Spy ${1:+--lcm-url="$1"}
