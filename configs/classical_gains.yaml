command: python -m agents.classical --episodes 10 --gains 0.25,0.5,0.75,1,1.5,2,3,5,7,10,15,20,30,40,60
  --out configs/classical_gains.yaml
seeds: 0 .. 9
one_tuning:
  PD+I: 3.0
  PD+FF+I: 3.0
one_tuning_best:
  kind: PD+FF+I
  gain: 3.0
  log_geomean_vs_pd: -0.7197623375107346
per_scenario:
  CPRD-v0:
    PD+I: 7.0
    PD+FF+I: 7.0
  CPRD-Paper1-v0:
    PD+I: 40.0
    PD+FF+I: 40.0
  CPRD-Paper2-v0:
    PD+I: 60.0
    PD+FF+I: 60.0
  CPRD-Saturating-v0:
    PD+I: 0.25
    PD+FF+I: 0.25
  CPRD-Elastic-v0:
    PD+I: 0.25
    PD+FF+I: 0.25
oracle:
  CPRD-v0:
    kind: PD+FF+I
    gain: 7.0
  CPRD-Paper1-v0:
    kind: PD+FF+I
    gain: 40.0
  CPRD-Paper2-v0:
    kind: PD+I
    gain: 60.0
  CPRD-Saturating-v0:
    kind: PD+FF
    gain: null
  CPRD-Elastic-v0:
    kind: PD
    gain: null
table:
- scenario: CPRD-v0
  kind: PD
  gain: null
  rmse_mm: 12.61229891951292
  failures: 0
  rmse_vs_pd: 1.0
- scenario: CPRD-v0
  kind: PD+FF
  gain: null
  rmse_mm: 12.620117645214163
  failures: 0
  rmse_vs_pd: 1.0006199286705095
- scenario: CPRD-v0
  kind: PD+I
  gain: 0.25
  rmse_mm: 7.253003371931733
  failures: 0
  rmse_vs_pd: 0.5750738559415495
- scenario: CPRD-v0
  kind: PD+I
  gain: 0.5
  rmse_mm: 4.889009401001046
  failures: 0
  rmse_vs_pd: 0.3876382436065714
- scenario: CPRD-v0
  kind: PD+I
  gain: 0.75
  rmse_mm: 3.6391033563896387
  failures: 0
  rmse_vs_pd: 0.2885360852619388
- scenario: CPRD-v0
  kind: PD+I
  gain: 1.0
  rmse_mm: 2.886823485285569
  failures: 0
  rmse_vs_pd: 0.22888955484707593
- scenario: CPRD-v0
  kind: PD+I
  gain: 1.5
  rmse_mm: 2.045478160209188
  failures: 0
  rmse_vs_pd: 0.1621812306592701
- scenario: CPRD-v0
  kind: PD+I
  gain: 2.0
  rmse_mm: 1.5998659322662727
  failures: 0
  rmse_vs_pd: 0.12684966812759768
- scenario: CPRD-v0
  kind: PD+I
  gain: 3.0
  rmse_mm: 1.1627043573453613
  failures: 0
  rmse_vs_pd: 0.09218813832159509
- scenario: CPRD-v0
  kind: PD+I
  gain: 5.0
  rmse_mm: 0.8847008014419517
  failures: 0
  rmse_vs_pd: 0.07014587959639941
- scenario: CPRD-v0
  kind: PD+I
  gain: 7.0
  rmse_mm: 0.8400167934857926
  failures: 0
  rmse_vs_pd: 0.06660298799183817
- scenario: CPRD-v0
  kind: PD+I
  gain: 10.0
  rmse_mm: 0.8896759413430345
  failures: 0
  rmse_vs_pd: 0.0705403469280756
- scenario: CPRD-v0
  kind: PD+I
  gain: 15.0
  rmse_mm: 1.0547211787715036
  failures: 0
  rmse_vs_pd: 0.08362640193531318
- scenario: CPRD-v0
  kind: PD+I
  gain: 20.0
  rmse_mm: 1.324369135456767
  failures: 0
  rmse_vs_pd: 0.10500616453101902
- scenario: CPRD-v0
  kind: PD+I
  gain: 30.0
  rmse_mm: 54.70314191204825
  failures: 0
  rmse_vs_pd: 4.337285554453134
- scenario: CPRD-v0
  kind: PD+I
  gain: 40.0
  rmse_mm: 64.40431608987885
  failures: 0
  rmse_vs_pd: 5.106469209212662
- scenario: CPRD-v0
  kind: PD+I
  gain: 60.0
  rmse_mm: 64.94700144686604
  failures: 0
  rmse_vs_pd: 5.149497475546215
- scenario: CPRD-v0
  kind: PD+FF+I
  gain: 0.25
  rmse_mm: 7.245150707857047
  failures: 0
  rmse_vs_pd: 0.5744512363759335
- scenario: CPRD-v0
  kind: PD+FF+I
  gain: 0.5
  rmse_mm: 4.880723208902845
  failures: 0
  rmse_vs_pd: 0.3869812506070333
- scenario: CPRD-v0
  kind: PD+FF+I
  gain: 0.75
  rmse_mm: 3.631973448492848
  failures: 0
  rmse_vs_pd: 0.28797077136141275
- scenario: CPRD-v0
  kind: PD+FF+I
  gain: 1.0
  rmse_mm: 2.88075692903273
  failures: 0
  rmse_vs_pd: 0.22840855163810084
- scenario: CPRD-v0
  kind: PD+FF+I
  gain: 1.5
  rmse_mm: 2.0408974627914107
  failures: 0
  rmse_vs_pd: 0.16181803775946574
- scenario: CPRD-v0
  kind: PD+FF+I
  gain: 2.0
  rmse_mm: 1.5962250232751827
  failures: 0
  rmse_vs_pd: 0.1265609888777381
- scenario: CPRD-v0
  kind: PD+FF+I
  gain: 3.0
  rmse_mm: 1.160183686787811
  failures: 0
  rmse_vs_pd: 0.0919882801852128
- scenario: CPRD-v0
  kind: PD+FF+I
  gain: 5.0
  rmse_mm: 0.8832717653581916
  failures: 0
  rmse_vs_pd: 0.07003257463170744
- scenario: CPRD-v0
  kind: PD+FF+I
  gain: 7.0
  rmse_mm: 0.8391297441534229
  failures: 0
  rmse_vs_pd: 0.06653265590265836
- scenario: CPRD-v0
  kind: PD+FF+I
  gain: 10.0
  rmse_mm: 0.8892026057800813
  failures: 0
  rmse_vs_pd: 0.070502817246455
- scenario: CPRD-v0
  kind: PD+FF+I
  gain: 15.0
  rmse_mm: 1.0545183915685148
  failures: 0
  rmse_vs_pd: 0.08361032340718101
- scenario: CPRD-v0
  kind: PD+FF+I
  gain: 20.0
  rmse_mm: 1.3242578544819856
  failures: 0
  rmse_vs_pd: 0.10499734132000162
- scenario: CPRD-v0
  kind: PD+FF+I
  gain: 30.0
  rmse_mm: 55.51959430539928
  failures: 0
  rmse_vs_pd: 4.40202017567971
- scenario: CPRD-v0
  kind: PD+FF+I
  gain: 40.0
  rmse_mm: 66.9173486062072
  failures: 0
  rmse_vs_pd: 5.305721742978758
- scenario: CPRD-v0
  kind: PD+FF+I
  gain: 60.0
  rmse_mm: 63.226708221063134
  failures: 0
  rmse_vs_pd: 5.013099405949135
- scenario: CPRD-Paper1-v0
  kind: PD
  gain: null
  rmse_mm: 0.2575464136554463
  failures: 0
  rmse_vs_pd: 1.0
- scenario: CPRD-Paper1-v0
  kind: PD+FF
  gain: null
  rmse_mm: 0.05504530297567421
  failures: 0
  rmse_vs_pd: 0.21372964272496356
- scenario: CPRD-Paper1-v0
  kind: PD+I
  gain: 0.25
  rmse_mm: 0.22718875888570184
  failures: 0
  rmse_vs_pd: 0.8821274412682839
- scenario: CPRD-Paper1-v0
  kind: PD+I
  gain: 0.5
  rmse_mm: 0.20993890723194458
  failures: 0
  rmse_vs_pd: 0.8151497986409839
- scenario: CPRD-Paper1-v0
  kind: PD+I
  gain: 0.75
  rmse_mm: 0.1955135040095761
  failures: 0
  rmse_vs_pd: 0.7591389110591158
- scenario: CPRD-Paper1-v0
  kind: PD+I
  gain: 1.0
  rmse_mm: 0.18261557044628401
  failures: 0
  rmse_vs_pd: 0.7090588754638723
- scenario: CPRD-Paper1-v0
  kind: PD+I
  gain: 1.5
  rmse_mm: 0.16138777062698775
  failures: 0
  rmse_vs_pd: 0.6266356744648652
- scenario: CPRD-Paper1-v0
  kind: PD+I
  gain: 2.0
  rmse_mm: 0.14561580653500758
  failures: 0
  rmse_vs_pd: 0.5653963666906929
- scenario: CPRD-Paper1-v0
  kind: PD+I
  gain: 3.0
  rmse_mm: 0.12498685639929599
  failures: 0
  rmse_vs_pd: 0.48529837641811374
- scenario: CPRD-Paper1-v0
  kind: PD+I
  gain: 5.0
  rmse_mm: 0.1041844763803447
  failures: 0
  rmse_vs_pd: 0.4045269934130241
- scenario: CPRD-Paper1-v0
  kind: PD+I
  gain: 7.0
  rmse_mm: 0.09358286980876881
  failures: 0
  rmse_vs_pd: 0.3633631254285953
- scenario: CPRD-Paper1-v0
  kind: PD+I
  gain: 10.0
  rmse_mm: 0.08371774562436261
  failures: 0
  rmse_vs_pd: 0.32505886778281
- scenario: CPRD-Paper1-v0
  kind: PD+I
  gain: 15.0
  rmse_mm: 0.07247776594794578
  failures: 0
  rmse_vs_pd: 0.281416327718346
- scenario: CPRD-Paper1-v0
  kind: PD+I
  gain: 20.0
  rmse_mm: 0.06487781838578095
  failures: 0
  rmse_vs_pd: 0.25190728717572647
- scenario: CPRD-Paper1-v0
  kind: PD+I
  gain: 30.0
  rmse_mm: 0.057013890002547404
  failures: 0
  rmse_vs_pd: 0.22137326314635616
- scenario: CPRD-Paper1-v0
  kind: PD+I
  gain: 40.0
  rmse_mm: 0.054278807968189846
  failures: 0
  rmse_vs_pd: 0.21075349952574277
- scenario: CPRD-Paper1-v0
  kind: PD+I
  gain: 60.0
  rmse_mm: 0.05523174986822284
  failures: 0
  rmse_vs_pd: 0.21445357783981264
- scenario: CPRD-Paper1-v0
  kind: PD+FF+I
  gain: 0.25
  rmse_mm: 0.05755752226617985
  failures: 0
  rmse_vs_pd: 0.22348407593507444
- scenario: CPRD-Paper1-v0
  kind: PD+FF+I
  gain: 0.5
  rmse_mm: 0.06017988589550484
  failures: 0
  rmse_vs_pd: 0.23366617706436166
- scenario: CPRD-Paper1-v0
  kind: PD+FF+I
  gain: 0.75
  rmse_mm: 0.0620298516107776
  failures: 0
  rmse_vs_pd: 0.24084921521665253
- scenario: CPRD-Paper1-v0
  kind: PD+FF+I
  gain: 1.0
  rmse_mm: 0.06331776361417664
  failures: 0
  rmse_vs_pd: 0.24584991386789468
- scenario: CPRD-Paper1-v0
  kind: PD+FF+I
  gain: 1.5
  rmse_mm: 0.06498620101022759
  failures: 0
  rmse_vs_pd: 0.2523281147186471
- scenario: CPRD-Paper1-v0
  kind: PD+FF+I
  gain: 2.0
  rmse_mm: 0.06605998548781451
  failures: 0
  rmse_vs_pd: 0.2564974000227844
- scenario: CPRD-Paper1-v0
  kind: PD+FF+I
  gain: 3.0
  rmse_mm: 0.06742740102814629
  failures: 0
  rmse_vs_pd: 0.2618067946321815
- scenario: CPRD-Paper1-v0
  kind: PD+FF+I
  gain: 5.0
  rmse_mm: 0.06864557487403025
  failures: 0
  rmse_vs_pd: 0.2665367142944047
- scenario: CPRD-Paper1-v0
  kind: PD+FF+I
  gain: 7.0
  rmse_mm: 0.06846759407064681
  failures: 0
  rmse_vs_pd: 0.26584565127062854
- scenario: CPRD-Paper1-v0
  kind: PD+FF+I
  gain: 10.0
  rmse_mm: 0.06618741566588669
  failures: 0
  rmse_vs_pd: 0.25699218531706797
- scenario: CPRD-Paper1-v0
  kind: PD+FF+I
  gain: 15.0
  rmse_mm: 0.06007370682628762
  failures: 0
  rmse_vs_pd: 0.23325390547529085
- scenario: CPRD-Paper1-v0
  kind: PD+FF+I
  gain: 20.0
  rmse_mm: 0.054633353604733856
  failures: 0
  rmse_vs_pd: 0.2121301276507934
- scenario: CPRD-Paper1-v0
  kind: PD+FF+I
  gain: 30.0
  rmse_mm: 0.04860920742808248
  failures: 0
  rmse_vs_pd: 0.1887396012942095
- scenario: CPRD-Paper1-v0
  kind: PD+FF+I
  gain: 40.0
  rmse_mm: 0.046497134614033916
  failures: 0
  rmse_vs_pd: 0.1805388549352477
- scenario: CPRD-Paper1-v0
  kind: PD+FF+I
  gain: 60.0
  rmse_mm: 0.04761685238062118
  failures: 0
  rmse_vs_pd: 0.1848864897972313
- scenario: CPRD-Paper2-v0
  kind: PD
  gain: null
  rmse_mm: 610.972255985499
  failures: 0
  rmse_vs_pd: 1.0
- scenario: CPRD-Paper2-v0
  kind: PD+FF
  gain: null
  rmse_mm: 611.0379873244418
  failures: 0
  rmse_vs_pd: 1.0001075848179666
- scenario: CPRD-Paper2-v0
  kind: PD+I
  gain: 0.25
  rmse_mm: 542.8566880929156
  failures: 0
  rmse_vs_pd: 0.8885128297966446
- scenario: CPRD-Paper2-v0
  kind: PD+I
  gain: 0.5
  rmse_mm: 476.63082646191134
  failures: 0
  rmse_vs_pd: 0.7801186089753048
- scenario: CPRD-Paper2-v0
  kind: PD+I
  gain: 0.75
  rmse_mm: 412.75588494302065
  failures: 0
  rmse_vs_pd: 0.6755722226326707
- scenario: CPRD-Paper2-v0
  kind: PD+I
  gain: 1.0
  rmse_mm: 352.1440584031651
  failures: 0
  rmse_vs_pd: 0.5763666925188874
- scenario: CPRD-Paper2-v0
  kind: PD+I
  gain: 1.5
  rmse_mm: 245.0665328333902
  failures: 0
  rmse_vs_pd: 0.40110910181690257
- scenario: CPRD-Paper2-v0
  kind: PD+I
  gain: 2.0
  rmse_mm: 163.64461936581773
  failures: 0
  rmse_vs_pd: 0.26784296301942345
- scenario: CPRD-Paper2-v0
  kind: PD+I
  gain: 3.0
  rmse_mm: 88.82681998440492
  failures: 0
  rmse_vs_pd: 0.1453860123994127
- scenario: CPRD-Paper2-v0
  kind: PD+I
  gain: 5.0
  rmse_mm: 54.956330081225
  failures: 0
  rmse_vs_pd: 0.08994897811289379
- scenario: CPRD-Paper2-v0
  kind: PD+I
  gain: 7.0
  rmse_mm: 39.95909496587127
  failures: 0
  rmse_vs_pd: 0.0654024705285794
- scenario: CPRD-Paper2-v0
  kind: PD+I
  gain: 10.0
  rmse_mm: 28.4711229512338
  failures: 0
  rmse_vs_pd: 0.04659969854982996
- scenario: CPRD-Paper2-v0
  kind: PD+I
  gain: 15.0
  rmse_mm: 19.372382716450822
  failures: 0
  rmse_vs_pd: 0.03170746711764046
- scenario: CPRD-Paper2-v0
  kind: PD+I
  gain: 20.0
  rmse_mm: 14.782413083056316
  failures: 0
  rmse_vs_pd: 0.024194900731150656
- scenario: CPRD-Paper2-v0
  kind: PD+I
  gain: 30.0
  rmse_mm: 10.189298338365457
  failures: 0
  rmse_vs_pd: 0.016677186629252265
- scenario: CPRD-Paper2-v0
  kind: PD+I
  gain: 40.0
  rmse_mm: 7.904644300429597
  failures: 0
  rmse_vs_pd: 0.012937812188671965
- scenario: CPRD-Paper2-v0
  kind: PD+I
  gain: 60.0
  rmse_mm: 5.640293846548514
  failures: 0
  rmse_vs_pd: 0.00923166934552652
- scenario: CPRD-Paper2-v0
  kind: PD+FF+I
  gain: 0.25
  rmse_mm: 542.9052459244947
  failures: 0
  rmse_vs_pd: 0.888592306124912
- scenario: CPRD-Paper2-v0
  kind: PD+FF+I
  gain: 0.5
  rmse_mm: 476.6650072599915
  failures: 0
  rmse_vs_pd: 0.7801745539020103
- scenario: CPRD-Paper2-v0
  kind: PD+FF+I
  gain: 0.75
  rmse_mm: 412.77972505913414
  failures: 0
  rmse_vs_pd: 0.6756112425977836
- scenario: CPRD-Paper2-v0
  kind: PD+FF+I
  gain: 1.0
  rmse_mm: 352.16495010792676
  failures: 0
  rmse_vs_pd: 0.57640088671438
- scenario: CPRD-Paper2-v0
  kind: PD+FF+I
  gain: 1.5
  rmse_mm: 245.09895736347912
  failures: 0
  rmse_vs_pd: 0.4011621721973843
- scenario: CPRD-Paper2-v0
  kind: PD+FF+I
  gain: 2.0
  rmse_mm: 163.67713612833842
  failures: 0
  rmse_vs_pd: 0.26789618436000334
- scenario: CPRD-Paper2-v0
  kind: PD+FF+I
  gain: 3.0
  rmse_mm: 88.83020030576041
  failures: 0
  rmse_vs_pd: 0.14539154509148242
- scenario: CPRD-Paper2-v0
  kind: PD+FF+I
  gain: 5.0
  rmse_mm: 54.96352833787678
  failures: 0
  rmse_vs_pd: 0.08996075975531907
- scenario: CPRD-Paper2-v0
  kind: PD+FF+I
  gain: 7.0
  rmse_mm: 39.970556202334464
  failures: 0
  rmse_vs_pd: 0.06542122954153115
- scenario: CPRD-Paper2-v0
  kind: PD+FF+I
  gain: 10.0
  rmse_mm: 28.485716115808508
  failures: 0
  rmse_vs_pd: 0.04662358370080326
- scenario: CPRD-Paper2-v0
  kind: PD+FF+I
  gain: 15.0
  rmse_mm: 19.3889718777989
  failures: 0
  rmse_vs_pd: 0.031734619187453066
- scenario: CPRD-Paper2-v0
  kind: PD+FF+I
  gain: 20.0
  rmse_mm: 14.800112427812527
  failures: 0
  rmse_vs_pd: 0.024223869877593587
- scenario: CPRD-Paper2-v0
  kind: PD+FF+I
  gain: 30.0
  rmse_mm: 10.20764372490476
  failures: 0
  rmse_vs_pd: 0.016707213175236275
- scenario: CPRD-Paper2-v0
  kind: PD+FF+I
  gain: 40.0
  rmse_mm: 7.924324475360271
  failures: 0
  rmse_vs_pd: 0.012970023430242877
- scenario: CPRD-Paper2-v0
  kind: PD+FF+I
  gain: 60.0
  rmse_mm: 5.673763150282725
  failures: 0
  rmse_vs_pd: 0.00928644974415563
- scenario: CPRD-Saturating-v0
  kind: PD
  gain: null
  rmse_mm: 3.1182500823417234
  failures: 0
  rmse_vs_pd: 1.0
- scenario: CPRD-Saturating-v0
  kind: PD+FF
  gain: null
  rmse_mm: 3.042477003516165
  failures: 0
  rmse_vs_pd: 0.9757001276919217
- scenario: CPRD-Saturating-v0
  kind: PD+I
  gain: 0.25
  rmse_mm: 3.2073111846876423
  failures: 0
  rmse_vs_pd: 1.028561244285781
- scenario: CPRD-Saturating-v0
  kind: PD+I
  gain: 0.5
  rmse_mm: 3.475396663086002
  failures: 0
  rmse_vs_pd: 1.1145342969015721
- scenario: CPRD-Saturating-v0
  kind: PD+I
  gain: 0.75
  rmse_mm: 3.733584611346399
  failures: 0
  rmse_vs_pd: 1.1973332839752786
- scenario: CPRD-Saturating-v0
  kind: PD+I
  gain: 1.0
  rmse_mm: 3.948237706518983
  failures: 0
  rmse_vs_pd: 1.2661709620012136
- scenario: CPRD-Saturating-v0
  kind: PD+I
  gain: 1.5
  rmse_mm: 4.28405790527144
  failures: 0
  rmse_vs_pd: 1.3738660441417276
- scenario: CPRD-Saturating-v0
  kind: PD+I
  gain: 2.0
  rmse_mm: 4.558262148130974
  failures: 0
  rmse_vs_pd: 1.4618013397783156
- scenario: CPRD-Saturating-v0
  kind: PD+I
  gain: 3.0
  rmse_mm: 5.143610564333735
  failures: 0
  rmse_vs_pd: 1.6495182966438084
- scenario: CPRD-Saturating-v0
  kind: PD+I
  gain: 5.0
  rmse_mm: 7.34242402432786
  failures: 0
  rmse_vs_pd: 2.3546616950023114
- scenario: CPRD-Saturating-v0
  kind: PD+I
  gain: 7.0
  rmse_mm: 10.358593533556725
  failures: 0
  rmse_vs_pd: 3.3219252016431264
- scenario: CPRD-Saturating-v0
  kind: PD+I
  gain: 10.0
  rmse_mm: 13.932794217988459
  failures: 0
  rmse_vs_pd: 4.468145225711114
- scenario: CPRD-Saturating-v0
  kind: PD+I
  gain: 15.0
  rmse_mm: 13.101101852209748
  failures: 1
  rmse_vs_pd: 4.201427565543803
- scenario: CPRD-Saturating-v0
  kind: PD+I
  gain: 20.0
  rmse_mm: 27.07129741011705
  failures: 0
  rmse_vs_pd: 8.681567127479148
- scenario: CPRD-Saturating-v0
  kind: PD+I
  gain: 30.0
  rmse_mm: 72.04226022877006
  failures: 0
  rmse_vs_pd: 23.103426064745978
- scenario: CPRD-Saturating-v0
  kind: PD+I
  gain: 40.0
  rmse_mm: 77.44349955046349
  failures: 0
  rmse_vs_pd: 24.835564020030574
- scenario: CPRD-Saturating-v0
  kind: PD+I
  gain: 60.0
  rmse_mm: 80.6549840363916
  failures: 0
  rmse_vs_pd: 25.865463611507977
- scenario: CPRD-Saturating-v0
  kind: PD+FF+I
  gain: 0.25
  rmse_mm: 3.163693326292378
  failures: 0
  rmse_vs_pd: 1.0145733160428645
- scenario: CPRD-Saturating-v0
  kind: PD+FF+I
  gain: 0.5
  rmse_mm: 3.4451912629584514
  failures: 0
  rmse_vs_pd: 1.1048476459499372
- scenario: CPRD-Saturating-v0
  kind: PD+FF+I
  gain: 0.75
  rmse_mm: 3.710381644755386
  failures: 0
  rmse_vs_pd: 1.1898922622553054
- scenario: CPRD-Saturating-v0
  kind: PD+FF+I
  gain: 1.0
  rmse_mm: 3.929601319883708
  failures: 0
  rmse_vs_pd: 1.2601944090810961
- scenario: CPRD-Saturating-v0
  kind: PD+FF+I
  gain: 1.5
  rmse_mm: 4.271174374528856
  failures: 0
  rmse_vs_pd: 1.3697343900401078
- scenario: CPRD-Saturating-v0
  kind: PD+FF+I
  gain: 2.0
  rmse_mm: 4.548709151212114
  failures: 0
  rmse_vs_pd: 1.458737763520286
- scenario: CPRD-Saturating-v0
  kind: PD+FF+I
  gain: 3.0
  rmse_mm: 5.137606059718131
  failures: 0
  rmse_vs_pd: 1.64759269591999
- scenario: CPRD-Saturating-v0
  kind: PD+FF+I
  gain: 5.0
  rmse_mm: 7.337845101834729
  failures: 0
  rmse_vs_pd: 2.353193268040965
- scenario: CPRD-Saturating-v0
  kind: PD+FF+I
  gain: 7.0
  rmse_mm: 10.349516925246318
  failures: 0
  rmse_vs_pd: 3.319014399728358
- scenario: CPRD-Saturating-v0
  kind: PD+FF+I
  gain: 10.0
  rmse_mm: 13.927787717286819
  failures: 0
  rmse_vs_pd: 4.466539677544855
- scenario: CPRD-Saturating-v0
  kind: PD+FF+I
  gain: 15.0
  rmse_mm: 13.096125077304507
  failures: 1
  rmse_vs_pd: 4.199831550223086
- scenario: CPRD-Saturating-v0
  kind: PD+FF+I
  gain: 20.0
  rmse_mm: 28.057677960212885
  failures: 0
  rmse_vs_pd: 8.997892157239137
- scenario: CPRD-Saturating-v0
  kind: PD+FF+I
  gain: 30.0
  rmse_mm: 69.55270191167051
  failures: 0
  rmse_vs_pd: 22.305042916711244
- scenario: CPRD-Saturating-v0
  kind: PD+FF+I
  gain: 40.0
  rmse_mm: 74.16750918584651
  failures: 0
  rmse_vs_pd: 23.784977864940412
- scenario: CPRD-Saturating-v0
  kind: PD+FF+I
  gain: 60.0
  rmse_mm: 78.5307816158451
  failures: 0
  rmse_vs_pd: 25.184247427926167
- scenario: CPRD-Elastic-v0
  kind: PD
  gain: null
  rmse_mm: 7.72507224454872
  failures: 0
  rmse_vs_pd: 1.0
- scenario: CPRD-Elastic-v0
  kind: PD+FF
  gain: null
  rmse_mm: 7.743143296407986
  failures: 0
  rmse_vs_pd: 1.0023392728620781
- scenario: CPRD-Elastic-v0
  kind: PD+I
  gain: 0.25
  rmse_mm: 8.013742912040744
  failures: 0
  rmse_vs_pd: 1.0373680217289525
- scenario: CPRD-Elastic-v0
  kind: PD+I
  gain: 0.5
  rmse_mm: 9.859228017472267
  failures: 0
  rmse_vs_pd: 1.2762635358432457
- scenario: CPRD-Elastic-v0
  kind: PD+I
  gain: 0.75
  rmse_mm: 11.057407993747798
  failures: 0
  rmse_vs_pd: 1.4313662893639056
- scenario: CPRD-Elastic-v0
  kind: PD+I
  gain: 1.0
  rmse_mm: 11.877667897337828
  failures: 0
  rmse_vs_pd: 1.5375478081411382
- scenario: CPRD-Elastic-v0
  kind: PD+I
  gain: 1.5
  rmse_mm: 36.761856092262086
  failures: 0
  rmse_vs_pd: 4.7587718183740595
- scenario: CPRD-Elastic-v0
  kind: PD+I
  gain: 2.0
  rmse_mm: 58.279798729805734
  failures: 1
  rmse_vs_pd: 7.544239961112532
- scenario: CPRD-Elastic-v0
  kind: PD+I
  gain: 3.0
  rmse_mm: 40.170094552334824
  failures: 0
  rmse_vs_pd: 5.199963609490032
- scenario: CPRD-Elastic-v0
  kind: PD+I
  gain: 5.0
  rmse_mm: 93.03211787574297
  failures: 2
  rmse_vs_pd: 12.042879979716965
- scenario: CPRD-Elastic-v0
  kind: PD+I
  gain: 7.0
  rmse_mm: 54.50566991217603
  failures: 2
  rmse_vs_pd: 7.055684165366679
- scenario: CPRD-Elastic-v0
  kind: PD+I
  gain: 10.0
  rmse_mm: 85.97378487826384
  failures: 2
  rmse_vs_pd: 11.129188460202707
- scenario: CPRD-Elastic-v0
  kind: PD+I
  gain: 15.0
  rmse_mm: 85.3609513690926
  failures: 2
  rmse_vs_pd: 11.0498580035065
- scenario: CPRD-Elastic-v0
  kind: PD+I
  gain: 20.0
  rmse_mm: 102.37930667576595
  failures: 2
  rmse_vs_pd: 13.252860741595136
- scenario: CPRD-Elastic-v0
  kind: PD+I
  gain: 30.0
  rmse_mm: 104.27924935665074
  failures: 2
  rmse_vs_pd: 13.498805714113095
- scenario: CPRD-Elastic-v0
  kind: PD+I
  gain: 40.0
  rmse_mm: 109.40082746981234
  failures: 2
  rmse_vs_pd: 14.161786971896891
- scenario: CPRD-Elastic-v0
  kind: PD+I
  gain: 60.0
  rmse_mm: 91.44860316756821
  failures: 2
  rmse_vs_pd: 11.837896173993698
- scenario: CPRD-Elastic-v0
  kind: PD+FF+I
  gain: 0.25
  rmse_mm: 8.019182997976214
  failures: 0
  rmse_vs_pd: 1.038072233387207
- scenario: CPRD-Elastic-v0
  kind: PD+FF+I
  gain: 0.5
  rmse_mm: 9.785070653999963
  failures: 0
  rmse_vs_pd: 1.266663966916931
- scenario: CPRD-Elastic-v0
  kind: PD+FF+I
  gain: 0.75
  rmse_mm: 11.023661980668532
  failures: 0
  rmse_vs_pd: 1.4269979142845555
- scenario: CPRD-Elastic-v0
  kind: PD+FF+I
  gain: 1.0
  rmse_mm: 11.605250684087627
  failures: 0
  rmse_vs_pd: 1.5022837737571966
- scenario: CPRD-Elastic-v0
  kind: PD+FF+I
  gain: 1.5
  rmse_mm: 31.98414940971741
  failures: 0
  rmse_vs_pd: 4.140304245347009
- scenario: CPRD-Elastic-v0
  kind: PD+FF+I
  gain: 2.0
  rmse_mm: 45.14777883035133
  failures: 1
  rmse_vs_pd: 5.844318007797318
- scenario: CPRD-Elastic-v0
  kind: PD+FF+I
  gain: 3.0
  rmse_mm: 36.63161529295072
  failures: 0
  rmse_vs_pd: 4.741912325648503
- scenario: CPRD-Elastic-v0
  kind: PD+FF+I
  gain: 5.0
  rmse_mm: 59.57719301988461
  failures: 1
  rmse_vs_pd: 7.712185871391157
- scenario: CPRD-Elastic-v0
  kind: PD+FF+I
  gain: 7.0
  rmse_mm: 63.81051184005717
  failures: 2
  rmse_vs_pd: 8.260183182763855
- scenario: CPRD-Elastic-v0
  kind: PD+FF+I
  gain: 10.0
  rmse_mm: 75.8385354180116
  failures: 2
  rmse_vs_pd: 9.817194327409414
- scenario: CPRD-Elastic-v0
  kind: PD+FF+I
  gain: 15.0
  rmse_mm: 83.70576439009689
  failures: 2
  rmse_vs_pd: 10.835596320690044
- scenario: CPRD-Elastic-v0
  kind: PD+FF+I
  gain: 20.0
  rmse_mm: 102.90790930430789
  failures: 2
  rmse_vs_pd: 13.321287626394168
- scenario: CPRD-Elastic-v0
  kind: PD+FF+I
  gain: 30.0
  rmse_mm: 113.32176978274535
  failures: 2
  rmse_vs_pd: 14.66934757311973
- scenario: CPRD-Elastic-v0
  kind: PD+FF+I
  gain: 40.0
  rmse_mm: 104.59184555264137
  failures: 2
  rmse_vs_pd: 13.539270862670278
- scenario: CPRD-Elastic-v0
  kind: PD+FF+I
  gain: 60.0
  rmse_mm: 83.74858313749795
  failures: 1
  rmse_vs_pd: 10.841139148775733
