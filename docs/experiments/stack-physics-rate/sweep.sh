#!/bin/bash
cd /work/main
for v in "25 4" "8 4" "10 4" "5 8" "5 4"; do set -- $v
 for t in stack-train stack-tower-4 stack-tower-5 stack-tower-6 stack-pyramid-3 stack-pyramid-4; do
  for seed in 1000000 2000000; do
   o=$(TMP_SS=$1 TMP_IT=$2 ${TR2:-target/release/tr2} eval --task $t --episodes 128 --seed $seed --json | python3 -c "import json,sys; print(json.load(sys.stdin)['successes'])")
   p=$(TMP_SS=$1 TMP_IT=$2 ${TR2:-target/release/tr2} eval --task $t --checkpoint static/models/stack-gpt2-lift-home-plinth-247/latest.safetensors --episodes 128 --seed $seed --json | python3 -c "import json,sys; print(json.load(sys.stdin)['successes'])")
   echo "$1x$2 $t $seed oracle $o policy $p"
  done
 done
done
