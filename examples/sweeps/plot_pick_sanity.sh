#!/usr/bin/env bash
# Mean +- SD over the packings of each design in a sweep's results.csv (variant = design): peak cutting force and
# cutting energy as bar charts (gnuplot), and the table they are drawn from.
#   bash examples/sweeps/plot_pick_sanity.sh out/sweeps/pick_sanity
set -euo pipefail
dir="${1:?usage: plot_pick_sanity.sh SWEEP_OUT_DIR}"
csv="$dir/results.csv"
table="$dir/sanity_table.dat"
# Columns by name: variant, peak_cutting_force_N, cutting_energy_J, status.
awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
  $col["status"] == "ok" {
    v = $col["variant"]; f = $col["peak_cutting_force_N"]; e = $col["cutting_energy_J"] * 1e3
    n[v]++; sf[v] += f; sf2[v] += f * f; se[v] += e; se2[v] += e * e
    if (!(v in order)) { order[v] = ++k; name[k] = v }
  }
  END {
    print "# design n force_mean_N force_sd_N energy_mean_mJ energy_sd_mJ"
    for (j = 1; j <= k; ++j) { v = name[j]; m = sf[v] / n[v]; me = se[v] / n[v]
      sd = n[v] > 1 ? sqrt((sf2[v] - n[v] * m * m) / (n[v] - 1)) : 0
      sde = n[v] > 1 ? sqrt((se2[v] - n[v] * me * me) / (n[v] - 1)) : 0
      printf "%s %d %.4f %.4f %.4f %.4f\n", v, n[v], m, sd, me, sde }
  }' "$csv" > "$table"
cat "$table"
gnuplot <<GP
set terminal pngcairo size 1100,450 font ",11"
set output "$dir/sanity.png"
set multiplot layout 1,2 title "picking pose: mean +- SD over packings"
set termoption noenhanced
set offsets 0.6, 0.6, 0, 0
set style fill solid 0.6 border -1
set boxwidth 0.6
set grid ytics
set yrange [0:*]
set ylabel "peak cutting force [N]"
plot "$table" using 0:3:4:xtic(1) with boxerrorbars notitle lc rgb "#4a7ab5"
set ylabel "cutting energy [mJ]"
plot "$table" using 0:5:6:xtic(1) with boxerrorbars notitle lc rgb "#b5804a"
unset multiplot
GP
echo "wrote $dir/sanity.png and $table"
