"""University-1652's evaluation, as its baseline repository computes it (test.py's feature
normalisation, evaluate_gpu.py's evaluate / compute_mAP and its main loop), on .npy inputs.

usage: u1652_eval.py Q.npy QL.npy G.npy GL.npy official|sample4geo OUT.json

sample4geo: gallery labels without a query become -1 first (Sample4Geo's loader). The parity
test feeds descriptors without exact ties (numpy's unstable argsort makes those ambiguous).
"""
import json
import sys

import numpy as np
import torch


def evaluate(qf, ql, gf, gl):
    query = qf.view(-1, 1)
    score = torch.mm(gf, query)
    score = score.squeeze(1).cpu()
    score = score.numpy()
    # predict index
    index = np.argsort(score)  # from small to large
    index = index[::-1]
    # good index
    query_index = np.argwhere(gl == ql)
    good_index = query_index
    junk_index = np.argwhere(gl == -1)
    CMC_tmp = compute_mAP(index, good_index, junk_index)
    return CMC_tmp


def compute_mAP(index, good_index, junk_index):
    ap = 0
    cmc = torch.IntTensor(len(index)).zero_()
    if good_index.size == 0:  # if empty
        cmc[0] = -1
        return ap, cmc
    # remove junk_index
    mask = np.in1d(index, junk_index, invert=True)
    index = index[mask]
    # find good_index index
    ngood = len(good_index)
    mask = np.in1d(index, good_index)
    rows_good = np.argwhere(mask == True)
    rows_good = rows_good.flatten()
    cmc[rows_good[0]:] = 1
    for i in range(ngood):
        d_recall = 1.0 / ngood
        precision = (i + 1) * 1.0 / (rows_good[i] + 1)
        if rows_good[i] != 0:
            old_precision = i * 1.0 / rows_good[i]
        else:
            old_precision = 1.0
        ap = ap + d_recall * (old_precision + precision) / 2
    return ap, cmc


def normalise(ff):
    fnorm = torch.norm(ff, p=2, dim=1, keepdim=True)
    return ff.div(fnorm.expand_as(ff))


def main():
    qpath, qlpath, gpath, glpath, protocol, out = sys.argv[1:7]
    query_feature = normalise(torch.from_numpy(np.load(qpath)).float())
    gallery_feature = normalise(torch.from_numpy(np.load(gpath)).float())
    query_label = np.load(qlpath)
    gallery_label = np.load(glpath).copy()
    if protocol == "sample4geo":
        gallery_label[~np.isin(gallery_label, query_label)] = -1
    CMC = torch.IntTensor(len(gallery_label)).zero_()
    ap = 0.0
    for i in range(len(query_label)):
        ap_tmp, CMC_tmp = evaluate(query_feature[i], query_label[i], gallery_feature, gallery_label)
        if CMC_tmp[0] == -1:
            continue
        CMC = CMC + CMC_tmp
        ap += ap_tmp
    CMC = CMC.float()
    CMC = CMC / len(query_label)  # average CMC
    top1 = round(len(gallery_label) * 0.01)
    result = {"R@1": float(CMC[0] * 100), "R@5": float(CMC[4] * 100), "R@10": float(CMC[9] * 100),
              "R@top1": float(CMC[top1] * 100), "AP": ap / len(query_label) * 100, "top1_index": top1,
              "cmc": [float(c) for c in CMC]}
    with open(out, "w") as f:
        json.dump(result, f)


if __name__ == "__main__":
    main()
