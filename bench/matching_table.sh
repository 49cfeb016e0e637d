#!/bin/sh
# Regenerates the tables of docs/matching.md with monoscope-cli match (at most 1000 features
# per image, one keypoint per location; seed 42; truth |H x - x'| < 3 px).
# Usage: [EXTRACTOR=sift|surf|usurf] bench/matching_table.sh [BUILD_DIR] [DATA_DIR]
# (about 7 minutes on a busy 2-core machine; EXTRACTOR defaults to sift, OpenCV's)
set -eu
BUILD=${1:-build}
DATA=${2:-../shared/data/oxford}
CLI="$BUILD/app/cli/monoscope-cli"
EXTRACTOR=${EXTRACTOR:-sift}
ext() { [ "$1" = boat ] && echo pgm || echo ppm; }
run() {  # seq pair matcher sigma [--set ...]: prints "P R returned"
  seq=$1 pair=$2 matcher=$3 sigma=$4
  shift 4
  e=$(ext "$seq")
  "$CLI" match --matcher "$matcher" "$DATA/$seq/img1.$e" "$DATA/$seq/img$pair.$e" \
    --homography "$DATA/$seq/H1to${pair}p" --sigma "$sigma" --extractor "$EXTRACTOR" --summary "$@" |
    awk '{ for (i = 1; i <= NF; ++i) { if ($i == "precision") p = $(i+1); if ($i == "recall") r = $(i+1);
           if ($i == "returned") { n = $(i+1); sub(",", "", n) } } print p, r, n }'
}

echo "### $EXTRACTOR: default parameters, sigma = 5 px: precision / recall (matches returned)"
echo
echo "| pair | hungarian | hungarian-desc | nn | ratio (0.8) | mutual |"
echo "|---|---|---|---|---|---|"
for pair in 2 3; do
  for seq in graf boat bikes; do
    line="| $seq 1→$pair |"
    for m in hungarian hungarian-desc nn ratio mutual; do
      set -- $(run $seq $pair $m 5)
      line="$line $1 / $2 ($3) |"
    done
    echo "$line"
  done
done

echo
echo "### $EXTRACTOR: Hungarian with the spatial term vs the prediction noise sigma (1→2 pairs)"
echo
echo "| pair | sigma 2 px | sigma 5 px | sigma 10 px | sigma 20 px | best baseline precision (ratio 0.8) |"
echo "|---|---|---|---|---|---|"
for seq in graf boat bikes; do
  line="| $seq 1→2 |"
  for s in 2 5 10 20; do
    set -- $(run $seq 2 hungarian $s)
    line="$line $1 / $2 |"
  done
  set -- $(run $seq 2 ratio 5)
  echo "$line $1 / $2 |"
done

echo
echo "### $EXTRACTOR at matched recall (1→2, sigma 5 px): each baseline operating point, and the best"
echo "### Hungarian precision among non-match costs 0.30, 0.35, ..., 1.60 with recall >= the baseline's"
echo
echo "| pair | baseline | baseline P / R | Hungarian P / R (non-match cost) | Hungarian higher? |"
echo "|---|---|---|---|---|"
for seq in graf boat bikes; do
  curve=""
  nm=30
  while [ $nm -le 160 ]; do
    c=$(printf "0.%02d" $nm); [ $nm -ge 100 ] && c=$(printf "1.%02d" $((nm - 100)))
    set -- $(run $seq 2 hungarian 5 --set match_nonmatch_cost=$c)
    curve="$curve $c:$1:$2"
    nm=$((nm + 5))
  done
  for b in "nn" "mutual" "ratio 0.6" "ratio 0.7" "ratio 0.8" "ratio 0.9" \
           "hungarian-desc 0.6" "hungarian-desc 0.8" "hungarian-desc 1.0" "hungarian-desc 1.2" "hungarian-desc 1.4"; do
    set -- $b
    m=$1 arg=${2:-}
    case $m in
      ratio) set -- $(run $seq 2 ratio 5 --set match_ratio=$arg) ;;
      hungarian-desc) set -- $(run $seq 2 hungarian-desc 5 --set match_nonmatch_cost=$arg) ;;
      *) set -- $(run $seq 2 $m 5) ;;
    esac
    bp=$1 br=$2
    best=$(echo "$curve" | tr ' ' '\n' | awk -F: -v br="$br" 'NF == 3 && $3 >= br && $2 > bp { bp = $2; bc = $1; brr = $3 }
             END { if (bc == "") print "none"; else print bp " / " brr " (" bc ")" }')
    hp=$(echo "$best" | awk '{ print $1 }')
    verdict=$(awk -v h="$hp" -v b="$bp" 'BEGIN { print (h != "none" && h + 0 > b + 0) ? "yes" : "**no**" }')
    echo "| $seq 1→2 | $b | $bp / $br | $best | $verdict |"
  done
done
