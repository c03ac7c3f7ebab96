# if ... then if ... then ... nested 50,000 deep.
# expect: 1:2599: error: expression nested too deeply (limit 200)
# exit: 1
printf 'let x = '
i=0
while [ $i -lt 50000 ]; do printf 'if true then '; i=$((i + 1)); done
printf '1'
i=0
while [ $i -lt 50000 ]; do printf ' else 2'; i=$((i + 1)); done
printf '\n'
