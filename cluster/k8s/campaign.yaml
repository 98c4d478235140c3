# An ftarm detection campaign on Kubernetes: N shards as an Indexed Job, then the merge.
# Not run by CI (no cluster here); the Slurm recipe beside it is the one checked on a real
# one-node cluster (cluster/slurm/one-node-check.sh). See docs/fdi.md § Campaigns on a cluster.
#
#   kubectl apply -f cluster/k8s/campaign.yaml          # the PVC and the shard job
#   kubectl wait --for=condition=complete --timeout=2h job/ftarm-campaign-shards
#   kubectl apply -f cluster/k8s/campaign-merge.yaml    # then the merge
#
# The image holds only the xtask binary (target/release/xtask, as /usr/local/bin/ftarm) and the
# robot and spec files (as /ftarm/...); `completions` and FTARM_SHARDS must be the same N.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: ftarm-campaign
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: ftarm-campaign-shards
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: ftarm:latest
          env:
            - name: FTARM_SHARDS
              value: "8"
          command: ["/bin/sh", "-c"]
          # JOB_COMPLETION_INDEX is 0-based; shards are numbered from 1. A retried index
          # resumes its own folder.
          args:
            - |
              set -e
              k=$((JOB_COMPLETION_INDEX + 1))
              dir=/campaign/shard-$k
              resume=""; [ -e "$dir/runs.jsonl" ] && resume=--resume
              exec ftarm campaign --spec /ftarm/fixtures/campaigns/reference.json \
                --robot /ftarm/fixtures/sirts.json --shard "$k/$FTARM_SHARDS" \
                --out "$dir" --jobs 1 --quiet $resume
          resources:
            requests: {cpu: "1", memory: 256Mi}
            limits: {cpu: "1", memory: 512Mi}
          volumeMounts:
            - {name: campaign, mountPath: /campaign}
      volumes:
        - name: campaign
          persistentVolumeClaim: {claimName: ftarm-campaign}
