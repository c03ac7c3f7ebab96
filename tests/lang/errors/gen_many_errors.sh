# 10,000 broken lines: the first 20 errors, then one note, then stop.
# expect-stderr: 20 errors
# exit: 1
i=0
while [ $i -lt 10000 ]; do printf 'let = %d\n' $i; i=$((i + 1)); done
