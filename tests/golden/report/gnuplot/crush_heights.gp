# Draws crush_heights.png and crush_heights.svg; run from the output directory.
set datafile separator ','
set terminal pngcairo noenhanced size 900,800 font 'Sans,11'
set output 'crush_heights.png'
set title 'Height of every crush against axial strain (pinned.db)'
set grid
set key below Left reverse
set xlabel 'axial strain [-]'
set ylabel 'crush height z above the bottom platen [mm]'
set yrange [0:72]
plot 'crushes.csv' skip 1 u 2:($6*1e3) w p pt 7 ps 0.35 lc rgb '#999999' t 'a crush', 'crush_mean_height.csv' skip 1 u 3:($4*1e3) w lp pt 5 ps 0.7 lw 2 lc rgb '#1f4e9c' t 'mean height per 0.0025 strain', (x >= 0.04829677747 && x <= 0.1095416667) ? 1e3*(0.02731216945 + -0.1134292435*x) : 1/0 w l lw 3 lc rgb '#c0392b' t 'fit to all crushes: dz/dstrain = -0.1134 m, -0.1575 m/s = -1.575 x platen speed', 1e3*0.036*(1-x) w l dt 3 lw 2 lc rgb '#666666' t 'H/2: lower | upper half', 'crush_mean_height_lower.csv' skip 1 u 3:($4*1e3) w lp pt 4 ps 0.7 lw 1 lc rgb '#1e8449' t 'lower half: mean height', (x >= 0.05108438158 && x <= 0.1095416667) ? 1e3*(0.01323694766 + 0.04191108443*x) : 1/0 w l lw 3 lc rgb '#1e8449' t 'lower half fit: dz/dstrain = 0.04191 m; away from the bottom platen 0.05821 m/s = 0.5821 x platen speed', 'crush_mean_height_upper.csv' skip 1 u 3:($4*1e3) w lp pt 4 ps 0.7 lw 1 lc rgb '#8e44ad' t 'upper half: mean height', (x >= 0.04829677747 && x <= 0.05477052331) ? 1e3*(0.03590131749 + 0.2501140822*x) : 1/0 w l lw 3 lc rgb '#8e44ad' t 'upper half fit: dz/dstrain = 0.2501 m; away from the top platen -0.4474 m/s = -4.474 x platen speed'
unset output
reset
set datafile separator ','
set terminal svg noenhanced size 900,800 font 'Sans,11' background '#ffffff'
set output 'crush_heights.svg'
set title 'Height of every crush against axial strain (pinned.db)'
set grid
set key below Left reverse
set xlabel 'axial strain [-]'
set ylabel 'crush height z above the bottom platen [mm]'
set yrange [0:72]
plot 'crushes.csv' skip 1 u 2:($6*1e3) w p pt 7 ps 0.35 lc rgb '#999999' t 'a crush', 'crush_mean_height.csv' skip 1 u 3:($4*1e3) w lp pt 5 ps 0.7 lw 2 lc rgb '#1f4e9c' t 'mean height per 0.0025 strain', (x >= 0.04829677747 && x <= 0.1095416667) ? 1e3*(0.02731216945 + -0.1134292435*x) : 1/0 w l lw 3 lc rgb '#c0392b' t 'fit to all crushes: dz/dstrain = -0.1134 m, -0.1575 m/s = -1.575 x platen speed', 1e3*0.036*(1-x) w l dt 3 lw 2 lc rgb '#666666' t 'H/2: lower | upper half', 'crush_mean_height_lower.csv' skip 1 u 3:($4*1e3) w lp pt 4 ps 0.7 lw 1 lc rgb '#1e8449' t 'lower half: mean height', (x >= 0.05108438158 && x <= 0.1095416667) ? 1e3*(0.01323694766 + 0.04191108443*x) : 1/0 w l lw 3 lc rgb '#1e8449' t 'lower half fit: dz/dstrain = 0.04191 m; away from the bottom platen 0.05821 m/s = 0.5821 x platen speed', 'crush_mean_height_upper.csv' skip 1 u 3:($4*1e3) w lp pt 4 ps 0.7 lw 1 lc rgb '#8e44ad' t 'upper half: mean height', (x >= 0.04829677747 && x <= 0.05477052331) ? 1e3*(0.03590131749 + 0.2501140822*x) : 1/0 w l lw 3 lc rgb '#8e44ad' t 'upper half fit: dz/dstrain = 0.2501 m; away from the top platen -0.4474 m/s = -4.474 x platen speed'
unset output
