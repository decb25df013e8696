# Draws stress_strain.png and stress_strain.svg; run from the output directory.
set datafile separator ','
set terminal pngcairo noenhanced size 900,650 font 'Sans,11'
set output 'stress_strain.png'
set multiplot title 'Axial stress, crush rate and bond-break rate against axial strain (pinned.db)'
set lmargin 12
set rmargin 4
set xrange [0:0.121]
set origin 0,0.36
set size 1,0.58
set key top left
set grid
set xlabel ''
set format x ''
set ylabel 'axial stress sigma_zz [MPa]'
set label 1 'first crush' at 0.03,9 point pt 6 ps 1.5 offset 1,-1
plot 'stress_strain.csv' skip 1 u 3:($4/1e6) w l lw 2 lc rgb '#1f4e9c' t 'sigma_zz (top platen)', 'drops.csv' skip 1 u 2:($4/1e6) w p pt 9 ps 1.3 lc rgb '#c0392b' t 'drop start', '' skip 1 u 3:($5/1e6) w p pt 11 ps 1.3 lc rgb '#c0392b' t 'drop end'
unset label 1
set origin 0,0
set size 1,0.38
set format x '%g'
set key top left
set xlabel 'axial strain (H0-H)/H0 [-]'
set ylabel 'events per 0.001 strain [-]'
set style fill solid 0.6 noborder
set boxwidth 0.001 absolute
plot 'rates.csv' skip 1 u 3:4 w boxes lc rgb '#e67e22' t 'crushes', '' skip 1 u 3:5 w steps lw 2 lc rgb '#27ae60' t 'bond breaks'
unset multiplot
unset output
reset
set datafile separator ','
set terminal svg noenhanced size 900,650 font 'Sans,11' background '#ffffff'
set output 'stress_strain.svg'
set multiplot title 'Axial stress, crush rate and bond-break rate against axial strain (pinned.db)'
set lmargin 12
set rmargin 4
set xrange [0:0.121]
set origin 0,0.36
set size 1,0.58
set key top left
set grid
set xlabel ''
set format x ''
set ylabel 'axial stress sigma_zz [MPa]'
set label 1 'first crush' at 0.03,9 point pt 6 ps 1.5 offset 1,-1
plot 'stress_strain.csv' skip 1 u 3:($4/1e6) w l lw 2 lc rgb '#1f4e9c' t 'sigma_zz (top platen)', 'drops.csv' skip 1 u 2:($4/1e6) w p pt 9 ps 1.3 lc rgb '#c0392b' t 'drop start', '' skip 1 u 3:($5/1e6) w p pt 11 ps 1.3 lc rgb '#c0392b' t 'drop end'
unset label 1
set origin 0,0
set size 1,0.38
set format x '%g'
set key top left
set xlabel 'axial strain (H0-H)/H0 [-]'
set ylabel 'events per 0.001 strain [-]'
set style fill solid 0.6 noborder
set boxwidth 0.001 absolute
plot 'rates.csv' skip 1 u 3:4 w boxes lc rgb '#e67e22' t 'crushes', '' skip 1 u 3:5 w steps lw 2 lc rgb '#27ae60' t 'bond breaks'
unset multiplot
unset output
