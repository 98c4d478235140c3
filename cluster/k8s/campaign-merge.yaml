# The merge of the shards of cluster/k8s/campaign.yaml, applied once that job is complete.
apiVersion: batch/v1
kind: Job
metadata:
  name: ftarm-campaign-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: ftarm:latest
          command: ["/bin/sh", "-c"]
          args:
            - exec ftarm campaign merge --out /campaign/merged $(seq -f /campaign/shard-%g 1 8)
          volumeMounts:
            - {name: campaign, mountPath: /campaign}
      volumes:
        - name: campaign
          persistentVolumeClaim: {claimName: ftarm-campaign}
